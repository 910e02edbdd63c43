//! `planner-host compile`: solves the plan, encodes the policy table and writes it atomically.

use super::common::PlanArgs;
use planner_host::atomic::{check_target, write_atomically};
use planner_host::compile::fingerprint::hex;
use planner_host::compile::sign::{read_signing_key, seal};
use planner_host::compile::{check_size, compile};
use planner_host::pipeline::{Plan, Progress};
use planner_host::scenario::Setting;
use std::io::Write;
use std::path::PathBuf;

/// Flags.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    plan: PlanArgs,
    /// Output file: the table image for the flight computer.
    #[arg(short = 'o', long = "output", value_name = "FILE", default_value = "policy.bin")]
    output: PathBuf,
    /// Override platform.calm_wind_mps (m/s): a measured wind slower than this is the observation
    /// "calm" (its direction is mostly estimation error). It changes the plan and the fingerprint, and
    /// the table stores it for the flight code.
    #[arg(long, value_name = "MPS", allow_hyphen_values = true)]
    min_wind_mps: Option<f64>,
    /// Sign the table with this private key (from `planner-host keygen`): the output is then the signed
    /// envelope (policy-runtime/signed-envelope.md), not the raw table. Needs --sequence.
    #[arg(long, value_name = "KEY", requires = "sequence")]
    sign: Option<PathBuf>,
    /// The signed sequence number (1 … 4294967295): the flight computer activates a signed table only
    /// if its sequence is above the active table's, so each uplink takes a larger one. Only with --sign.
    #[arg(long, value_name = "N", requires = "sign", value_parser = clap::value_parser!(u32).range(1..))]
    sequence: Option<u32>,
    /// Refuse a table larger than this many bytes (the flight computer's slot), with an error naming
    /// both sizes; nothing is written.
    #[arg(long, value_name = "BYTES")]
    max_bytes: Option<usize>,
    /// One JSON object instead of text.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    time: super::common::TimeArgs,
}

/// Plans, compiles, writes (temporary file, then rename) and prints what was written.
pub fn run(args: Args) -> Result<(), super::CliError> {
    let mut out = super::Out::lock();
    let (mut scenario, mode, objective) = args.plan.resolve()?;
    if let Some(calm) = args.min_wind_mps {
        scenario.set_by_flag("--min-wind-mps", Setting::CalmWindMps(calm))?; // before the plan is solved
    }
    args.time.apply(&mut scenario)?;
    if scenario.time.is_some() {
        drop(out);
        let flags = super::compile_timed::Flags {
            output: &args.output,
            sign: args.sign.as_deref(),
            sequence: args.sequence,
            max_bytes: args.max_bytes,
            json: args.json,
        };
        return super::compile_timed::run(&scenario, mode, objective, &flags);
    }
    // A bad output path is refused before the plan is solved.
    check_target(&args.output).map_err(|e| format!("{}: cannot write: {e}", args.output.display()))?;
    // So is a bad signing key.
    let signer = args.sign.as_deref().map(read_signing_key).transpose()?;
    let plan = Plan::run(&scenario, mode, objective, Progress::Terminal)?;
    let table = compile(&plan)?;
    check_size(table.bytes.len(), args.max_bytes)?;
    let written = write_image(&args.output, &table.bytes, signer.as_ref(), args.sequence)?;
    let signature = &written.signature;
    let sol = &plan.solution;
    if args.json {
        let json = serde_json::json!({
            "output": args.output.display().to_string(),
            "size_bytes": written.size_bytes,
            "table_size_bytes": table.bytes.len(),
            "signed": signature.is_some(),
            "key_id": signature.as_ref().map(|s| s.1.clone()),
            "sequence": signature.as_ref().map(|s| s.2),
            "states": table.states,
            "bits_per_entry": table.bits_per_entry,
            "alphabet_len": table.alphabet_len,
            "crc32": table.crc32,
            "crc32_hex": format!("{:08x}", table.crc32),
            "fingerprint": hex(&table.fingerprint),
            "min_wind_mps": scenario.platform.calm_wind_mps as f32,
            "mode": mode,
            "objective": objective,
            "sweeps": sol.sweeps,
            "converged": sol.converged,
        });
        out.json(&json)?;
        return Ok(());
    }
    let label = written.text_header(&mut out, &args.output)?;
    writeln!(
        out,
        "{label}: {} bytes, {} states, {} bits per entry, alphabet of {} commands, CRC-32 0x{:08x}",
        table.bytes.len(),
        table.states,
        table.bits_per_entry,
        table.alphabet_len,
        table.crc32
    )?;
    let verdict = if sol.converged {
        format!("converged in {} sweeps", sol.sweeps)
    } else {
        format!("NOT CONVERGED after {} sweeps (residual {:.3e})", sol.sweeps, sol.residual)
    };
    writeln!(out, "  mode {}, objective {}, value iteration {verdict}", mode, objective)?;
    writeln!(out, "  fingerprint {}", hex(&table.fingerprint))?;
    Ok(())
}

/// What was written: the image's size and, when signed, the envelope's size, key id and sequence.
pub(super) struct Written {
    /// Bytes in the file (the envelope's when signed).
    pub size_bytes: usize,
    /// `(envelope bytes, key id in hex, sequence)` of a signed image.
    pub signature: Option<(usize, String, u32)>,
}

/// Seals `table` in the signed envelope when `signer` and `sequence` are both given, writes the image
/// atomically to `output` (a temporary file, then a rename) and says what it wrote: the one write path
/// of both table versions.
pub(super) fn write_image(
    output: &std::path::Path,
    table: &[u8],
    signer: Option<&ed25519_dalek::SigningKey>,
    sequence: Option<u32>,
) -> Result<Written, super::CliError> {
    let signed = match (signer, sequence) {
        (Some(key), Some(sequence)) => Some((seal(table, key, sequence)?, key, sequence)),
        _ => None,
    };
    let written = signed.as_ref().map_or(table, |(envelope, _, _)| envelope.as_slice());
    write_atomically(output, |out| out.write_all(written))
        .map_err(|e| format!("{}: cannot write: {e}", output.display()))?;
    let signature = signed.as_ref().map(|(envelope, key, sequence)| {
        (envelope.len(), hex(&policy_runtime::envelope::key_id(key.verifying_key().as_bytes())), *sequence)
    });
    Ok(Written { size_bytes: written.len(), signature })
}

impl Written {
    /// Prints the envelope's line of a signed image and returns the label of the table's own line:
    /// the output path, or an indented "table" under the envelope's line.
    pub(super) fn text_header(
        &self,
        out: &mut super::Out,
        output: &std::path::Path,
    ) -> Result<String, super::CliError> {
        Ok(match &self.signature {
            Some((size, id, sequence)) => {
                writeln!(
                    out,
                    "{}: signed envelope of {size} bytes, key id {id}, sequence {sequence}, around the table:",
                    output.display()
                )?;
                "  table".to_string()
            }
            None => output.display().to_string(),
        })
    }
}
