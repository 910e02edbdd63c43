//! `planner-host inspect` of a time-sliced table (format version 3): the header, the time axis (epoch
//! as RFC 3339 UTC, bin length, horizon end), the layout (blocks and their bases, the timeline's
//! entries and their widths), how many (state, slice) changes each slice stores, and the alphabet.

use super::inspect::hemisphere;
use planner_host::compile::fingerprint::hex;
use planner_host::report::CommandSummary;
use planner_host::wind::grib2::rfc3339;
use policy_runtime::envelope::Envelope;
use policy_runtime::SlicedPolicy;
use std::path::Path;

/// UTC seconds as RFC 3339 (`…Z`), or the number itself when chrono cannot hold it.
pub fn utc(time_unix_s: i64) -> String {
    chrono::DateTime::from_timestamp(time_unix_s, 0).map_or_else(|| format!("{time_unix_s} s"), rfc3339)
}

/// Per slice, how many timeline entries (states whose command changes there) it stores; slice 0 has
/// none (it is the blocks' bases). Read from the keys (`table-format.md`, version 3: a key is
/// `position·slices + slice`).
pub fn entries_per_slice(policy: &SlicedPolicy<'_>) -> Vec<usize> {
    let t = policy.table();
    let slices = u32::from(t.slices);
    let mut counts = vec![0usize; usize::from(t.slices)];
    for j in 0..t.entry_count().unwrap_or(0) {
        if let Some(c) = t.timeline_entry(j).and_then(|(key, _)| counts.get_mut((key % slices) as usize)) {
            *c += 1;
        }
    }
    counts
}

/// Prints a loaded time-sliced table of `size_bytes` (text, or one JSON object with `json`); `signed`
/// is its envelope, the envelope's size and the signature's status.
pub fn print(
    out: &mut super::Out,
    file: &Path,
    policy: &SlicedPolicy<'_>,
    size_bytes: usize,
    signed: Option<(&Envelope<'_>, usize, &str)>,
    json: bool,
) -> Result<(), super::CliError> {
    let t = policy.table();
    let g = &t.grid;
    let blocks = t.blocks().unwrap_or(0);
    let per_slice = entries_per_slice(policy);
    let entries = t.entry_count().unwrap_or(0);
    let horizon_end = t.horizon_end_unix_s().map(utc);
    let alphabet: Vec<CommandSummary> = t.alphabet.iter().map(CommandSummary::new).collect();
    if json {
        let mut value = serde_json::json!({
            "file": file.display().to_string(),
            "size_bytes": size_bytes,
            "version": t.version,
            "time_sliced": true,
            "crc32": policy.crc32(),
            "crc32_hex": format!("{:08x}", policy.crc32()),
            "fingerprint": hex(&t.fingerprint),
            "grid": {
                "center_lat_deg": g.center_lat_deg, "center_lon_deg": g.center_lon_deg,
                "nx": g.nx, "ny": g.ny, "nz": g.nz, "cell_m": g.cell_m,
                "lowest_layer_alt_m": g.lowest_layer_alt_m, "layer_spacing_m": g.layer_spacing_m,
                "sectors": g.sectors,
            },
            "goal": [t.goal.0, t.goal.1],
            "min_wind_mps": t.min_wind_mps,
            "states": policy.state_count(),
            "epoch": utc(t.epoch_unix_s),
            "epoch_unix_s": t.epoch_unix_s,
            "bin_s": t.bin_s,
            "slices": t.slices,
            "horizon_end": horizon_end,
            "block_states": t.block_states,
            "blocks": blocks,
            "changes": entries,
            "base_bytes": t.data.len(),
            "timeline_bytes": t.keys.len() + t.values.len(),
            "key_bits": t.key_bits(),
            "value_bits": t.value_bits(),
            "entries_per_slice": per_slice,
            "alphabet_len": t.alphabet.len(),
            "alphabet": alphabet,
            "signed": signed.is_some(),
        });
        if let Some((e, envelope_bytes, signature)) = signed {
            value["envelope_size_bytes"] = envelope_bytes.into();
            value["key_id"] = hex(&e.key_id).into();
            value["sequence"] = e.sequence.into();
            value["signature"] = signature.into();
        }
        return out.json(&value);
    }
    writeln!(
        out,
        "{}: valid time-sliced policy table, format version {}, {size_bytes} bytes, CRC-32 0x{:08x}",
        file.display(),
        t.version,
        policy.crc32()
    )?;
    match signed {
        Some((e, envelope_bytes, signature)) => writeln!(
            out,
            "signature    {signature}{}: signed envelope of {envelope_bytes} bytes, key id {}, sequence {}",
            if signature == "valid" { "" } else { " (no --key)" },
            hex(&e.key_id),
            e.sequence
        )?,
        None => writeln!(out, "signature    none: an unsigned raw table")?,
    }
    writeln!(out, "fingerprint  {}", hex(&t.fingerprint))?;
    writeln!(
        out,
        "grid         {} × {} cells of {} m centred on {}, {}; {} layers from {} m every {} m; {} wind sectors + calm",
        g.nx,
        g.ny,
        g.cell_m,
        hemisphere(g.center_lat_deg, 'N', 'S'),
        hemisphere(g.center_lon_deg, 'E', 'W'),
        g.nz,
        g.lowest_layer_alt_m,
        g.layer_spacing_m,
        g.sectors
    )?;
    writeln!(out, "goal         cell ({}, {}), station keeping in every slice", t.goal.0, t.goal.1)?;
    writeln!(out, "calm wind    below {} m/s", t.min_wind_mps)?;
    writeln!(
        out,
        "time         {} slices of {} s from {} (epoch {} s) to {}",
        t.slices,
        t.bin_s,
        utc(t.epoch_unix_s),
        t.epoch_unix_s,
        horizon_end.as_deref().unwrap_or("?")
    )?;
    writeln!(
        out,
        "blocks       {blocks} of {} states ({} states per slice), bases of slice 0: {} bytes",
        t.block_states,
        policy.state_count(),
        t.data.len()
    )?;
    writeln!(
        out,
        "timeline     {entries} changes of (state, slice), {}-bit keys and {}-bit values: {} bytes",
        t.key_bits(),
        t.value_bits(),
        t.keys.len() + t.values.len()
    )?;
    let listed: Vec<String> = per_slice.iter().map(usize::to_string).collect();
    writeln!(out, "changes per slice: {}", listed.join(" "))?;
    writeln!(out, "alphabet     {} commands:", t.alphabet.len())?;
    for (index, command) in alphabet.iter().enumerate() {
        writeln!(out, "  {index:>2}: {command}")?;
    }
    Ok(())
}
