//! `planner-host keygen`: a new Ed25519 key pair for signing tables (`compile --sign`), written once.

use planner_host::compile::fingerprint::hex;
use planner_host::compile::sign::{generate, write_key_pair};
use policy_runtime::envelope::key_id;
use std::path::PathBuf;

/// Flags.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The private key file to create (mode 0600; its public key goes to KEY.pub). Both must not exist.
    #[arg(short = 'o', long = "output", value_name = "KEY")]
    output: PathBuf,
    /// One JSON object instead of text.
    #[arg(long)]
    json: bool,
}

/// Generates the key from the operating system's randomness and writes the two files.
pub fn run(args: Args) -> Result<(), super::CliError> {
    let mut out = super::Out::lock();
    let key = generate()?;
    let public = write_key_pair(&args.output, &key)?;
    let id = hex(&key_id(key.verifying_key().as_bytes()));
    if args.json {
        let json = serde_json::json!({
            "private_key": args.output.display().to_string(),
            "public_key": public.display().to_string(),
            "key_id": id,
            "public_key_hex": hex(key.verifying_key().as_bytes()),
        });
        return out.json(&json);
    }
    writeln!(out, "{}: Ed25519 private key (32-byte seed as 64 hex digits, mode 0600)", args.output.display())?;
    writeln!(out, "{}: public key, key id {id}", public.display())?;
    Ok(())
}
