//! `planner-host flash-image`: a compiled table or signed envelope as an Intel HEX slot image for a
//! programmer (probe-rs, OpenOCD), checked by the firmware's own boot first (flash_image.rs).

use firmware_example::signature::{KeyPolicy, PublicKey};
use planner_host::atomic::{check_target, write_atomically};
use planner_host::compile::sign::read_public_key;
use planner_host::flash_image::slot_image;
use std::io::Write;
use std::path::PathBuf;

/// Flags.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The table or signed envelope (`planner-host compile -o`).
    file: PathBuf,
    /// The slot's start address: 0x20000 (slot A) or 0x60000 (slot B) of the example memory map.
    #[arg(long, value_name = "ADDR", value_parser = parse_address)]
    base: u64,
    /// Output file (Intel HEX, I32HEX).
    #[arg(short = 'o', long = "output", value_name = "FILE.hex")]
    output: PathBuf,
    /// The public key the firmware is built with (`FIRMWARE_UPLINK_KEY`): the image is checked as that
    /// firmware boots it. Needed for a signed envelope; without it the firmware takes raw tables.
    #[arg(long, value_name = "KEY.pub")]
    key: Option<PathBuf>,
    /// The record's sequence for a raw table (a signed envelope's is the one it signs).
    #[arg(long, value_name = "N", default_value_t = 1)]
    sequence: u32,
    /// One JSON object instead of text.
    #[arg(long)]
    json: bool,
}

/// A hex (`0x…`) or decimal address.
fn parse_address(s: &str) -> Result<u64, String> {
    let parsed = match s.strip_prefix("0x").or_else(|| s.strip_prefix("0X")) {
        Some(hex) => u64::from_str_radix(hex, 16),
        None => s.parse(),
    };
    parsed.map_err(|e| format!("not an address (0x20000 or 131072): {e}"))
}

/// Reads the image, lays it out, checks it boots, writes the HEX (temporary file, then rename).
pub fn run(args: Args) -> Result<(), super::CliError> {
    let mut out = super::Out::lock();
    check_target(&args.output).map_err(|e| format!("{}: cannot write: {e}", args.output.display()))?;
    let keys = match &args.key {
        None => KeyPolicy::Unsigned,
        Some(path) => {
            let key = PublicKey::new(read_public_key(path)?.to_bytes());
            // One key for the life of the process: the firmware's boot keeps its key list.
            KeyPolicy::Signed(Box::leak(Box::new([key])))
        }
    };
    let image = super::inspect::read(&args.file)?;
    let slot =
        slot_image(&image, args.base, args.sequence, keys).map_err(|e| format!("{}: {e}", args.file.display()))?;
    let text = slot.to_ihex().map_err(|e| format!("{}: {e:?}", args.output.display()))?;
    write_atomically(&args.output, |f| f.write_all(text.as_bytes()))
        .map_err(|e| format!("{}: cannot write: {e}", args.output.display()))?;
    let (start, record_at) = (slot.region.offset, slot.region.trailer_offset());
    if args.json {
        let json = serde_json::json!({
            "output": args.output.display().to_string(),
            "slot": slot.region.name.to_string(),
            "base": start,
            "image_bytes": image.len(),
            "record_address": record_at,
            "sequence": slot.sequence,
            "signed": args.key.is_some(),
        });
        return out.json(&json);
    }
    writeln!(
        out,
        "{}: slot {} image, {} bytes at {start:#07x}, committed record (sequence {}) at {record_at:#07x}",
        args.output.display(),
        slot.region.name,
        image.len(),
        slot.sequence
    )?;
    Ok(())
}
