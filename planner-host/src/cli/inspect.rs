//! `planner-host inspect`: loads a table with policy-runtime (the flight side's own checks) and prints its
//! header and alphabet; an invalid table is one line naming the file and the reason, exit 1.

use planner_host::report::{rejection, TableSummary};
use policy_runtime::Policy;
use std::path::{Path, PathBuf};

/// Flags.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The table image.
    #[arg(value_name = "FILE")]
    file: PathBuf,
    /// One JSON object instead of text.
    #[arg(long)]
    json: bool,
}

/// Reads `file`, at most one byte more than the largest table (so `/dev/zero` or a huge file is
/// refused after a bounded read, by the runtime's own size rule); the error names the file.
pub fn read(file: &Path) -> Result<Vec<u8>, super::CliError> {
    use std::io::Read;
    let cannot = |e: std::io::Error| format!("{}: cannot read: {e}", file.display());
    let mut bytes = Vec::new();
    std::fs::File::open(file)
        .and_then(|f| f.take(policy_runtime::MAX_IMAGE_BYTES as u64 + 1).read_to_end(&mut bytes))
        .map_err(cannot)?;
    Ok(bytes)
}

/// Loads `bytes` (read from `file`) with policy-runtime; an invalid table is one line naming the file and
/// the reason (bad magic, unsupported version, CRC mismatch, truncated, corrupt, trailing bytes,
/// inconsistent).
pub fn load<'a>(file: &Path, bytes: &'a [u8]) -> Result<Policy<'a>, super::CliError> {
    Policy::from_bytes(bytes).map_err(|e| format!("{}: invalid policy table: {}", file.display(), rejection(e)).into())
}

/// Latitude or longitude with its hemisphere letter.
fn hemisphere(value: f64, positive: char, negative: char) -> String {
    format!("{:.4}° {}", value.abs(), if value < 0.0 { negative } else { positive })
}

/// Loads and prints.
pub fn run(args: Args) -> Result<(), super::CliError> {
    let mut out = super::Out::lock();
    let bytes = read(&args.file)?;
    let policy = load(&args.file, &bytes)?;
    let s = TableSummary::new(&policy, bytes.len());
    if args.json {
        let mut json = serde_json::to_value(&s)?;
        json["file"] = serde_json::Value::String(args.file.display().to_string());
        json["crc32_hex"] = serde_json::Value::String(format!("{:08x}", s.crc32));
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
