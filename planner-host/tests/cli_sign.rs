//! Signed tables through the real binary: `keygen` writes a key pair once (private key mode 0600),
//! `compile --sign KEY --sequence N` writes policy-runtime's envelope around the very table an unsigned
//! compile writes, `inspect --key PUB` verifies it; a wrong key, any altered byte, a bad key file or a
//! raw table under `--key` is exit 1 with one line, and flag misuse is clap's exit 2. The envelope
//! layout is checked against `policy-runtime/signed-envelope.md` by offset, not through the code.

mod common;

use common::{json, one_line_failure as fails_with_one_line, run_in as run, temp_dir};

#[test]
fn keygen_compile_sign_and_inspect_verify_end_to_end() {
    use std::os::unix::fs::PermissionsExt;
    let dir = temp_dir("e2e");
    let key = json(&run(&dir, &["keygen", "-o", "flight.key", "--json"]));
    assert_eq!(std::fs::metadata(dir.join("flight.key")).unwrap().permissions().mode() & 0o777, 0o600);
    let public = std::fs::read_to_string(dir.join("flight.key.pub")).unwrap();
    assert_eq!(public, format!("{}\n", key["public_key_hex"].as_str().unwrap()));
    assert_eq!(key["key_id"].as_str().unwrap(), &public[..16], "the key id is the key's first 8 bytes");

    let signed = json(&run(
        &dir,
        &["compile", "--mode", "2d", "--sign", "flight.key", "--sequence", "3", "-o", "signed.bin", "--json"],
    ));
    let plain = json(&run(&dir, &["compile", "--mode", "2d", "-o", "plain.bin", "--json"]));
    assert_eq!((signed["signed"].as_bool(), plain["signed"].as_bool()), (Some(true), Some(false)));
    assert_eq!(signed["key_id"], key["key_id"]);
    assert_eq!(signed["sequence"], 3);

    // The layout of signed-envelope.md, read by offset: magic, version 1, key id, sequence, length,
    // the table an unsigned compile writes, and 64 signature bytes.
    let envelope = std::fs::read(dir.join("signed.bin")).unwrap();
    let table = std::fs::read(dir.join("plain.bin")).unwrap();
    assert_eq!(&envelope[..4], b"AESG");
    assert_eq!(&envelope[4..6], &[1, 0]);
    assert_eq!(format!("{:02x?}", &envelope[6..14]).replace([',', ' ', '[', ']'], ""), key["key_id"].as_str().unwrap());
    assert_eq!(&envelope[14..18], &3u32.to_le_bytes());
    assert_eq!(&envelope[18..22], &(table.len() as u32).to_le_bytes());
    assert_eq!(&envelope[22..22 + table.len()], table.as_slice());
    assert_eq!(envelope.len(), 22 + table.len() + 64);
    assert_eq!(signed["size_bytes"], envelope.len());
    assert_eq!(signed["table_size_bytes"], table.len());

    let inspected = json(&run(&dir, &["inspect", "--key", "flight.key.pub", "signed.bin", "--json"]));
    assert_eq!(inspected["signed"], true);
    assert_eq!(inspected["signature"], "valid");
    assert_eq!(inspected["sequence"], 3);
    assert_eq!(inspected["key_id"], key["key_id"]);
    assert_eq!(inspected["envelope_size_bytes"], envelope.len());
    for field in ["crc32", "fingerprint"] {
        assert_eq!(inspected[field], plain[field], "{field}");
    }
    let text = String::from_utf8(run(&dir, &["inspect", "--key", "flight.key.pub", "signed.bin"]).stdout).unwrap();
    let line = format!(
        "signature    valid: signed envelope of {} bytes, key id {}, sequence 3",
        envelope.len(),
        key["key_id"]
    );
    assert!(text.contains(&line.replace('"', "")), "{text}");
    // Without --key the envelope is shown but its signature is not checked; a raw table says so.
    let unchecked = json(&run(&dir, &["inspect", "signed.bin", "--json"]));
    assert_eq!(unchecked["signature"], "not checked");
    let raw = json(&run(&dir, &["inspect", "plain.bin", "--json"]));
    assert_eq!(raw["signed"], false);
    // decide reads the table inside an envelope, with or without --key, and answers as for the raw one.
    let at = [
        "--east-m",
        "-30000",
        "--north-m",
        "12000",
        "--alt-m",
        "19400",
        "--wind-east-mps",
        "2",
        "--wind-north-mps",
        "1",
    ];
    let mut raw = json(&run(&dir, &[&["decide", "plain.bin", "--json"][..], &at].concat()));
    raw["file"] = "signed.bin".into();
    for file in
        [&["decide", "signed.bin", "--json"][..], &["decide", "--key", "flight.key.pub", "signed.bin", "--json"]]
    {
        assert_eq!(json(&run(&dir, &[file, &at].concat())), raw);
    }
    let line =
        fails_with_one_line(&run(&dir, &[&["decide", "--key", "flight.key.pub", "plain.bin"][..], &at].concat()));
    assert!(line.contains("plain.bin: not signed"), "{line}");
}

#[test]
fn wrong_key_altered_bytes_raw_tables_and_bad_key_files_are_one_line_errors() {
    let dir = temp_dir("reject");
    for name in ["a.key", "b.key"] {
        assert!(run(&dir, &["keygen", "-o", name]).status.success());
    }
    let out = run(&dir, &["compile", "--mode", "2d", "--sign", "a.key", "--sequence", "9", "-o", "s.bin"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let line = fails_with_one_line(&run(&dir, &["inspect", "--key", "b.key.pub", "s.bin"]));
    assert!(line.contains("s.bin: signed by key id") && line.contains("not by the given key"), "{line}");

    // One byte altered in the sequence, the table and the signature: each fails the signature.
    let envelope = std::fs::read(dir.join("s.bin")).unwrap();
    for offset in [14, 22 + 40, envelope.len() - 1] {
        let mut bad = envelope.clone();
        bad[offset] ^= 0x01;
        std::fs::write(dir.join("bad.bin"), &bad).unwrap();
        let line = fails_with_one_line(&run(&dir, &["inspect", "--key", "a.key.pub", "bad.bin", "--json"]));
        assert!(line.contains("bad.bin: signature does not verify"), "offset {offset}: {line}");
    }
    std::fs::write(dir.join("cut.bin"), &envelope[..envelope.len() - 1]).unwrap();
    let line = fails_with_one_line(&run(&dir, &["inspect", "--key", "a.key.pub", "cut.bin"]));
    assert!(line.contains("cut.bin: invalid signed envelope: signed envelope is truncated"), "{line}");

    // A raw table under --key.
    std::fs::write(dir.join("raw.bin"), &envelope[22..envelope.len() - 64]).unwrap();
    let line = fails_with_one_line(&run(&dir, &["inspect", "--key", "a.key.pub", "raw.bin"]));
    assert!(line.contains("raw.bin: not signed"), "{line}");

    // Bad key files: refused before anything is planned or written.
    std::fs::write(dir.join("junk.key"), "not a key\n").unwrap();
    let line = fails_with_one_line(&run(&dir, &["compile", "--sign", "junk.key", "--sequence", "1", "-o", "x.bin"]));
    assert!(line.contains("junk.key: not an Ed25519 private key file"), "{line}");
    assert!(!dir.join("x.bin").exists());
    let line = fails_with_one_line(&run(&dir, &["inspect", "--key", "a.key", "s.bin"]));
    assert!(
        line.contains("a.key: not a valid Ed25519 public key") || line.contains("s.bin: signed by key id"),
        "{line}"
    );
    let line = fails_with_one_line(&run(&dir, &["inspect", "--key", "missing.pub", "s.bin"]));
    assert!(line.contains("missing.pub: cannot read"), "{line}");
}

#[test]
fn keygen_never_overwrites_and_flag_misuse_is_a_usage_error() {
    let dir = temp_dir("flags");
    assert!(run(&dir, &["keygen", "-o", "k"]).status.success());
    let before = std::fs::read(dir.join("k")).unwrap();
    let line = fails_with_one_line(&run(&dir, &["keygen", "-o", "k"]));
    assert!(line.contains("k: already exists; refusing to overwrite a key"), "{line}");
    assert_eq!(std::fs::read(dir.join("k")).unwrap(), before);
    std::fs::remove_file(dir.join("k")).unwrap();
    let line = fails_with_one_line(&run(&dir, &["keygen", "-o", "k", "--json"]));
    assert!(line.contains("k.pub: already exists"), "{line}");
    assert!(!dir.join("k").exists(), "nothing written when KEY.pub exists");

    for args in [
        &["compile", "--sign", "k.pub", "-o", "x.bin"][..],
        &["compile", "--sequence", "2", "-o", "x.bin"],
        &["compile", "--sign", "k.pub", "--sequence", "0", "-o", "x.bin"],
        &["keygen"],
    ] {
        assert_eq!(run(&dir, args).status.code(), Some(2), "{args:?}");
    }
    for cmd in ["keygen", "compile", "inspect"] {
        let help = run(&dir, &[cmd, "--help"]);
        assert!(help.status.success() && String::from_utf8_lossy(&help.stdout).contains("--json"), "{cmd}");
    }
}
