//! `planner-host inspect`: loads a table with policy-runtime (the flight side's own checks) and prints its
//! header and alphabet; an invalid table is one line naming the file and the reason, exit 1. A signed
//! envelope is unwrapped first: with `--key` its signature is verified (a raw table, another key or an
//! altered byte is an error), without it the envelope's header is shown and the signature is not checked.

use planner_host::compile::fingerprint::hex;
use planner_host::compile::sign::{open, read_public_key, SignError};
use planner_host::report::{rejection, TableSummary};
use policy_runtime::envelope::{is_envelope, Envelope};
use policy_runtime::AnyPolicy;
use std::path::{Path, PathBuf};

/// Flags.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The table image, raw or a signed envelope.
    #[arg(value_name = "FILE")]
    file: PathBuf,
    /// Verify the signature with this public key (KEY.pub from `planner-host keygen`): the file must be
    /// an envelope signed by it.
    #[arg(long, value_name = "PUB")]
    key: Option<PathBuf>,
    /// One JSON object instead of text.
    #[arg(long)]
    json: bool,
}

/// Bytes read at most: the largest signed envelope (the largest table and its 86 envelope bytes) and one.
const READ_LIMIT: u64 = (policy_runtime::MAX_IMAGE_BYTES + policy_runtime::envelope::ENVELOPE_OVERHEAD) as u64 + 1;

/// Reads `file`, at most one byte more than the largest signed table (so `/dev/zero` or a huge file is
/// refused after a bounded read, by the runtime's own size rule); the error names the file.
pub fn read(file: &Path) -> Result<Vec<u8>, super::CliError> {
    use std::io::Read;
    let cannot = |e: std::io::Error| format!("{}: cannot read: {e}", file.display());
    let mut bytes = Vec::new();
    std::fs::File::open(file).and_then(|f| f.take(READ_LIMIT).read_to_end(&mut bytes)).map_err(cannot)?;
    Ok(bytes)
}

/// Loads `bytes` (read from `file`) with policy-runtime as a table of either kind (static version 2,
/// time-sliced version 3); an invalid table is one line naming the file and the reason (bad magic,
/// unsupported version, CRC mismatch, truncated, corrupt, trailing bytes, inconsistent).
pub fn load_any<'a>(file: &Path, bytes: &'a [u8]) -> Result<AnyPolicy<'a>, super::CliError> {
    AnyPolicy::from_bytes(bytes)
        .map_err(|e| format!("{}: invalid policy table: {}", file.display(), rejection(e)).into())
}

/// Latitude or longitude with its hemisphere letter.
pub fn hemisphere(value: f64, positive: char, negative: char) -> String {
    format!("{:.4}° {}", value.abs(), if value < 0.0 { negative } else { positive })
}

/// The envelope around the table, if the file is one, and whether its signature was verified.
pub struct Signed<'a> {
    /// The parsed envelope.
    pub envelope: Envelope<'a>,
    /// Whether its signature was verified (a key was given).
    pub verified: bool,
}

/// Unwraps an envelope (verifying it when `key` is given) and returns the table bytes.
pub fn unwrap<'a>(
    file: &Path,
    bytes: &'a [u8],
    key: Option<&Path>,
) -> Result<(&'a [u8], Option<Signed<'a>>), super::CliError> {
    let at = |e: SignError| format!("{}: {e}", file.display());
    let signed = match key {
        Some(key) => Some(Signed { envelope: open(bytes, &read_public_key(key)?).map_err(at)?, verified: true }),
        None if is_envelope(bytes) => {
            Some(Signed { envelope: Envelope::parse(bytes).map_err(|e| at(SignError::Envelope(e)))?, verified: false })
        }
        None => None,
    };
    Ok((signed.as_ref().map_or(bytes, |s| s.envelope.table), signed))
}

/// Loads and prints.
pub fn run(args: Args) -> Result<(), super::CliError> {
    let mut out = super::Out::lock();
    let bytes = read(&args.file)?;
    let (table, signed) = unwrap(&args.file, &bytes, args.key.as_deref())?;
    let signature = if signed.as_ref().is_some_and(|s| s.verified) { "valid" } else { "not checked" };
    let policy = match load_any(&args.file, table)? {
        AnyPolicy::Static(policy) => policy,
        AnyPolicy::Sliced(sliced) => {
            let envelope = signed.as_ref().map(|s| (&s.envelope, bytes.len(), signature));
            return super::inspect_sliced::print(&mut out, &args.file, &sliced, table.len(), envelope, args.json);
        }
        _ => return Err(format!("{}: a table kind this build cannot show", args.file.display()).into()),
    };
    let s = TableSummary::new(&policy, table.len());
    if args.json {
        let mut json = serde_json::to_value(&s)?;
        json["file"] = serde_json::Value::String(args.file.display().to_string());
        json["crc32_hex"] = serde_json::Value::String(format!("{:08x}", s.crc32));
        json["signed"] = serde_json::Value::Bool(signed.is_some());
        if let Some(e) = signed.as_ref().map(|s| &s.envelope) {
            json["envelope_size_bytes"] = bytes.len().into();
            json["key_id"] = hex(&e.key_id).into();
            json["sequence"] = e.sequence.into();
            json["signature"] = signature.into();
        }
        out.json(&json)?;
        return Ok(());
    }
    let g = &s.grid;
    let band_low = g.lowest_layer_alt_m - g.layer_spacing_m / 2.0;
    let band_high = g.lowest_layer_alt_m + (f32::from(g.nz) - 0.5) * g.layer_spacing_m;
    writeln!(
        out,
        "{}: valid policy table, format version {}, {} bytes, CRC-32 0x{:08x}",
        args.file.display(),
        s.version,
        s.size_bytes,
        s.crc32
    )?;
    match signed.as_ref().map(|s| &s.envelope) {
        Some(e) => writeln!(
            out,
            "signature    {signature}{}: signed envelope of {} bytes, key id {}, sequence {}",
            if signature == "valid" { "" } else { " (no --key)" },
            bytes.len(),
            hex(&e.key_id),
            e.sequence
        )?,
        None => writeln!(out, "signature    none: an unsigned raw table")?,
    }
    writeln!(out, "fingerprint  {}", s.fingerprint)?;
    writeln!(
        out,
        "grid         {} × {} cells of {} m centred on {}, {}",
        g.nx,
        g.ny,
        g.cell_m,
        hemisphere(g.center_lat_deg, 'N', 'S'),
        hemisphere(g.center_lon_deg, 'E', 'W')
    )?;
    writeln!(
        out,
        "layers       {} from {} m every {} m (accepted altitudes {band_low}–{band_high} m); {} wind sectors + calm",
        g.nz, g.lowest_layer_alt_m, g.layer_spacing_m, g.sectors
    )?;
    // Read from the table (validation makes it station keeping, alphabet entry 0).
    writeln!(
        out,
        "goal         cell ({}, {}), every layer and observation: {}",
        s.goal[0], s.goal[1], s.goal_command.meaning
    )?;
    writeln!(
        out,
        "calm wind    below {} m/s: observation 8 (calm), a command of its own per cell and layer",
        s.min_wind_mps
    )?;
    writeln!(out, "entries      {} states × {} bits = {} bytes", s.states, s.bits_per_entry, s.entries_bytes)?;
    writeln!(out, "alphabet     {} commands (index: states using it, command):", s.alphabet_len)?;
    for a in &s.alphabet {
        writeln!(out, "  {:>2}: {:>6}  {}", a.index, a.states, a.command)?;
    }
    Ok(())
}
