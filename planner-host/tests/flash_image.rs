//! `planner-host flash-image`: the HEX read back with the `ihex` crate's reader, laid into the
//! firmware's flash simulator and booted by the firmware's `Slots::boot_with`.

use firmware_example::flash::sim::SimFlash;
use firmware_example::flash::Flash;
use firmware_example::signature::{KeyPolicy, PublicKey};
use firmware_example::slots::{Slots, SLOTS};
use planner_host::compile::sign::{read_signing_key, seal};
use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_planner-host");
const TABLE: &[u8] = include_bytes!("../../firmware-example/tables/default-2d.bin");

fn key_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../firmware-example/keys")
}

fn run(args: &[&std::ffi::OsStr]) -> (bool, String) {
    let out = Command::new(BIN).arg("flash-image").args(args).output().unwrap();
    (out.status.success(), String::from_utf8_lossy(&out.stderr).into_owned())
}

/// The flash after programming the HEX into an erased part: every data record at its I32HEX address.
fn program(hex: &str) -> (Vec<u8>, Vec<(usize, usize)>) {
    let mut mem = vec![0xFFu8; firmware_example::flash::FLASH_BYTES];
    let (mut upper, mut spans, mut ended) = (0usize, Vec::new(), false);
    for record in ihex::Reader::new(hex) {
        match record.unwrap() {
            ihex::Record::ExtendedLinearAddress(u) => upper = usize::from(u) << 16,
            ihex::Record::Data { offset, value } => {
                let at = upper + usize::from(offset);
                mem[at..at + value.len()].copy_from_slice(&value);
                spans.push((at, value.len()));
            }
            ihex::Record::EndOfFile => ended = true,
            other => panic!("unexpected record {other:?}"),
        }
    }
    assert!(ended);
    (mem, spans)
}

#[test]
fn a_signed_slot_b_image_boots_with_its_sequence_and_table() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("flash-image-signed");
    std::fs::create_dir_all(&dir).unwrap();
    let envelope = seal(TABLE, &read_signing_key(&key_dir().join("test.key")).unwrap(), 3).unwrap();
    let (input, hex) = (dir.join("signed.bin"), dir.join("slot-b.hex"));
    std::fs::write(&input, &envelope).unwrap();
    let public = key_dir().join("test.pub");
    let (ok, err) = run(&[
        input.as_os_str(),
        "--base".as_ref(),
        "0x60000".as_ref(),
        "-o".as_ref(),
        hex.as_os_str(),
        "--key".as_ref(),
        public.as_os_str(),
    ]);
    assert!(ok, "{err}");
    let (mem, spans) = program(&std::fs::read_to_string(&hex).unwrap());
    // Only the envelope (0x60000 …) and the record (0x9FFE0 = 0x60000 + 256 KiB − 32) are written.
    let written: usize = spans.iter().map(|s| s.1).sum();
    assert_eq!(written, envelope.len() + 32);
    assert!(spans.iter().all(
        |&(at, n)| (0x60000..0x60000 + envelope.len()).contains(&at) || (0x9FFE0..0xA0000).contains(&(at + n - 1))
    ));
    // The record by hand: len, crc, seq 3, "WRIT", "VALD", "CONF", two reserved erased words.
    let record = &mem[0x9FFE0..0xA0000];
    assert_eq!(&record[0..4], &(envelope.len() as u32).to_le_bytes());
    assert_eq!(&record[8..12], &3u32.to_le_bytes());
    assert_eq!(&record[12..24], b"WRITVALDCONF");
    assert_eq!(&record[24..32], &[0xFF; 8]);
    static KEYS: std::sync::OnceLock<[PublicKey; 1]> = std::sync::OnceLock::new();
    let key = KEYS
        .get_or_init(|| [PublicKey::new(planner_host::compile::sign::read_public_key(&public).unwrap().to_bytes())]);
    let (slots, _) = Slots::boot_with(SimFlash::from_bytes(&mem), &[], KeyPolicy::Signed(key)).unwrap();
    assert_eq!((slots.active_slot(), slots.sequence()), ('B', 3));
    // The flown policy's CRC is the table's own, its last 4 bytes.
    assert_eq!(slots.policy().crc32().to_le_bytes(), TABLE[TABLE.len() - 4..]);
    // The flown table lies inside the envelope, after its 22-byte header, byte for byte.
    assert_eq!(slots.flash().read(SLOTS[1].offset + 22, TABLE.len()).unwrap(), TABLE);
    assert_eq!(&mem[0x60000..0x60000 + envelope.len()], &envelope[..]);
}

#[test]
fn a_raw_slot_a_image_boots_unsigned() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("flash-image-raw");
    std::fs::create_dir_all(&dir).unwrap();
    let (input, hex) = (dir.join("raw.bin"), dir.join("slot-a.hex"));
    std::fs::write(&input, TABLE).unwrap();
    let (ok, err) = run(&[
        input.as_os_str(),
        "--base".as_ref(),
        "131072".as_ref(),
        "-o".as_ref(),
        hex.as_os_str(),
        "--sequence".as_ref(),
        "4".as_ref(),
    ]);
    assert!(ok, "{err}");
    let text = std::fs::read_to_string(&hex).unwrap();
    // The first records: the extended linear address 0x0002 (slot A's 0x20000), then the table's first
    // 16 bytes at offset 0; "AERO" = 41 45 52 4F.
    assert!(text.starts_with(":020000040002F8\n:100000004145524F"), "{}", &text[..40]);
    let (mem, _) = program(&text);
    let (slots, _) = Slots::boot(SimFlash::from_bytes(&mem), &[]).unwrap();
    assert_eq!((slots.active_slot(), slots.sequence()), ('A', 4));
    assert_eq!(slots.flash().read(SLOTS[0].offset, TABLE.len()).unwrap(), TABLE);
    // --json: the record at 0x20000 + 0x40000 − 32 = 0x5FFE0 = 393184.
    let out = Command::new(BIN)
        .arg("flash-image")
        .args([
            input.as_os_str(),
            "--base".as_ref(),
            "0x20000".as_ref(),
            "-o".as_ref(),
            dir.join("j.hex").as_os_str(),
            "--json".as_ref(),
        ])
        .output()
        .unwrap();
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(
        (json["slot"].as_str(), json["record_address"].as_u64(), json["sequence"].as_u64()),
        (Some("A"), Some(393_184), Some(1))
    );
    assert_eq!(json["image_bytes"].as_u64(), Some(2248));
}

#[test]
fn a_bad_base_or_an_image_too_large_is_one_line_and_writes_nothing() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("flash-image-bad");
    std::fs::create_dir_all(&dir).unwrap();
    let (input, hex) = (dir.join("raw.bin"), dir.join("out.hex"));
    std::fs::write(&input, TABLE).unwrap();
    let (ok, err) = run(&[input.as_os_str(), "--base".as_ref(), "0x40000".as_ref(), "-o".as_ref(), hex.as_os_str()]);
    assert!(!ok);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("--base 0x40000 is not a slot start (slot A 0x20000, slot B 0x60000)"), "{err}");
    // 256 KiB − 32 + 1 bytes: one more than a slot holds besides its record.
    std::fs::write(&input, vec![0u8; 262_113]).unwrap();
    let (ok, err) = run(&[input.as_os_str(), "--base".as_ref(), "0x20000".as_ref(), "-o".as_ref(), hex.as_os_str()]);
    assert!(!ok);
    assert!(err.contains("262113 bytes do not fit a slot: at most 262112"), "{err}");
    // A signed envelope without --key cannot be checked as the firmware would: refused.
    let envelope = seal(TABLE, &read_signing_key(&key_dir().join("test.key")).unwrap(), 3).unwrap();
    std::fs::write(&input, envelope).unwrap();
    let (ok, err) = run(&[input.as_os_str(), "--base".as_ref(), "0x20000".as_ref(), "-o".as_ref(), hex.as_os_str()]);
    assert!(!ok && err.contains("no key is configured"), "{err}");
    assert!(!hex.exists());
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1, "no temporary left beside the target");
}
