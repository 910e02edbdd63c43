//! `planner-host compile` on a scenario with a `[time]` section (or `--bin-h`/`--horizon-h`): the
//! time-aware plan (docs/architecture.md §12) encoded as a time-sliced table (format version 3,
//! `compile::sliced::compile_timed`), optionally sealed in the signed envelope, which carries any table
//! image unchanged.

use planner_host::atomic::check_target;
use planner_host::compile::fingerprint::hex;
use planner_host::compile::sign::read_signing_key;
use planner_host::compile::sliced::{compile_timed, time_axis};
use planner_host::pipeline::Progress;
use planner_host::scenario::{Mode, Objective, Scenario};
use planner_host::timed_plan::TimedPlan;
use planner_host::wind::grib2::rfc3339;
use std::path::Path;

/// The flags of `compile` that the time-sliced table uses.
pub struct Flags<'a> {
    /// Output file.
    pub output: &'a Path,
    /// Private key to sign with.
    pub sign: Option<&'a Path>,
    /// Signed sequence number (with `sign`).
    pub sequence: Option<u32>,
    /// Size limit of the image, bytes.
    pub max_bytes: Option<usize>,
    /// One JSON object instead of text.
    pub json: bool,
}

/// Plans in time, compiles the time-sliced table, writes it atomically and prints what was written.
pub fn run(scenario: &Scenario, mode: Mode, objective: Objective, flags: &Flags<'_>) -> Result<(), super::CliError> {
    let output = flags.output;
    // A bad output path or signing key is refused before the plan is solved.
    check_target(output).map_err(|e| format!("{}: cannot write: {e}", output.display()))?;
    let signer = flags.sign.map(read_signing_key).transpose()?;
    // So is a time axis the table cannot store (without time.epoch the epoch is the wind's first valid
    // time, known only once the wind is read: compile_timed checks the axis again).
    let spec = scenario.time.clone().unwrap_or_default();
    let epoch = spec.epoch_time().ok().flatten().unwrap_or(chrono::DateTime::UNIX_EPOCH);
    time_axis(epoch, spec.bin_h * 3600.0)?;
    let plan = TimedPlan::run(scenario, mode, objective, Progress::Terminal)?;
    let table = compile_timed(&plan, flags.max_bytes)?;
    let written = super::compile::write_image(output, &table.bytes, signer.as_ref(), flags.sequence)?;
    let signature = &written.signature;
    let tp = &plan.policy;
    let epoch = rfc3339(tp.epoch);
    let ratio = table.raw_entry_bytes as f64 / table.bytes.len() as f64;
    let mut out = super::Out::lock();
    if flags.json {
        let json = serde_json::json!({
            "output": output.display().to_string(),
            "size_bytes": written.size_bytes,
            "table_size_bytes": table.bytes.len(),
            "format_version": policy_runtime::SLICED_FORMAT_VERSION,
            "signed": signature.is_some(),
            "key_id": signature.as_ref().map(|s| s.1.clone()),
            "sequence": signature.as_ref().map(|s| s.2),
            "slices": table.slices,
            "bin_s": tp.bin_s,
            "epoch": epoch,
            "epoch_unix_s": tp.epoch.timestamp(),
            "states": table.states,
            "alphabet_len": table.alphabet_len,
            "block_states": table.block_states,
            "changes": table.changes,
            "raw_entry_bytes": table.raw_entry_bytes,
            "compression_ratio": ratio,
            "crc32": table.crc32,
            "crc32_hex": format!("{:08x}", table.crc32),
            "fingerprint": hex(&table.fingerprint),
            "min_wind_mps": scenario.platform.calm_wind_mps as f32,
            "mode": mode,
            "objective": objective,
            "distinct_mdps": plan.mdp.distinct(),
            "converged": tp.converged(),
        });
        out.json(&json)?;
        return Ok(());
    }
    let label = written.text_header(&mut out, output)?;
    writeln!(
        out,
        "{label}: time-sliced table (format version {}), {} bytes, {} slices of {} s from {epoch}, {} states per slice, alphabet of {} commands, CRC-32 0x{:08x}",
        policy_runtime::SLICED_FORMAT_VERSION,
        table.bytes.len(),
        table.slices,
        tp.bin_s,
        table.states,
        table.alphabet_len,
        table.crc32
    )?;
    writeln!(
        out,
        "  blocks of {} states, {} changes of (state, slice) stored; {} bytes as static entries ({} × {} slices): compression {ratio:.2}×",
        table.block_states,
        table.changes,
        table.raw_entry_bytes,
        table.raw_entry_bytes / table.slices.max(1),
        table.slices
    )?;
    let verdict = if tp.converged() { "every bin converged" } else { "NOT CONVERGED in some bin" };
    writeln!(
        out,
        "  mode {mode}, objective {objective}, backward induction over {} distinct bin MDP(s): {verdict}",
        plan.mdp.distinct()
    )?;
    writeln!(out, "  fingerprint {}", hex(&table.fingerprint))?;
    Ok(())
}
