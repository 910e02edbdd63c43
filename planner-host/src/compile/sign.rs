//! Signed tables on the ground: Ed25519 key files, sealing a compiled table into policy-runtime's
//! signed envelope, and checking one (`planner-host keygen`, `compile --sign`, `inspect --key`).
//!
//! The envelope's bytes are policy-runtime's ([`policy_runtime::envelope`]: [`header`] and
//! [`Envelope::parse`], spec `policy-runtime/signed-envelope.md`); this module only adds the keys and
//! the signature. Verification is the firmware's rule: ed25519-dalek's `verify_strict` with the key
//! chosen by its key id.
//!
//! **Key files** are text, one line: 64 hexadecimal digits and a newline.
//! - The private key `KEY` holds the 32-byte Ed25519 **seed** (RFC 8032's secret key, from which the
//!   signing scalar and the public key are derived), written with mode 0600.
//! - The public key `KEY.pub` holds the 32-byte RFC 8032 encoding of the public key; its first 8
//!   bytes (16 digits) are the key id an envelope names.
//!
//! Upper- or lower-case digits are read; anything else (a missing or extra digit, a second line) is
//! refused with the file's name.

use ed25519_dalek::{Signature, Signer, SigningKey, VerifyingKey};
use policy_runtime::envelope::{header, is_envelope, key_id, Envelope, EnvelopeError, KEY_ID_LEN};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use super::fingerprint::hex;
use crate::atomic::create_atomically;

/// Mode of the private key file: read and write for its owner only.
pub const PRIVATE_KEY_MODE: u32 = 0o600;

/// Mode of the public key file (less the umask).
pub const PUBLIC_KEY_MODE: u32 = 0o644;

/// Why a key file or a signed table was refused.
#[derive(Debug, thiserror::Error)]
pub enum SignError {
    /// A key file could not be read.
    #[error("{}: cannot read: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// A key file does not hold 64 hex digits and a newline.
    #[error("{}: not an Ed25519 {what} key file (one line of 64 hexadecimal digits)", path.display())]
    Format {
        /// The file.
        path: PathBuf,
        /// "private" or "public".
        what: &'static str,
    },
    /// The public key's bytes are not a point of the curve.
    #[error("{}: not a valid Ed25519 public key (not a curve point)", path.display())]
    BadPoint {
        /// The file.
        path: PathBuf,
    },
    /// A key file to be created exists already.
    #[error("{}: already exists; refusing to overwrite a key", path.display())]
    Exists {
        /// The file.
        path: PathBuf,
    },
    /// A key file could not be written.
    #[error("{}: cannot write: {source}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// The operating system gave no randomness for a new key.
    #[error("cannot get randomness from the operating system for the key: {0}")]
    Random(getrandom::Error),
    /// The envelope is malformed, or the table too large for one (the runtime's reason, a leaf, is
    /// part of the message: the CLI prefixes the file's name to this one line).
    #[error("invalid signed envelope: {0}")]
    Envelope(EnvelopeError),
    /// A raw table where a signed one is required.
    #[error("not signed (a raw table), but a public key was given")]
    Unsigned,
    /// The envelope names another key.
    #[error("signed by key id {}, not by the given key {}", hex(found), hex(expected))]
    WrongKey {
        /// The envelope's key id.
        found: [u8; KEY_ID_LEN],
        /// The given key's id.
        expected: [u8; KEY_ID_LEN],
    },
    /// The signature does not verify (strict Ed25519).
    #[error("signature does not verify: the envelope was altered or not signed by this key")]
    BadSignature,
}

/// `KEY.pub` beside `KEY`.
pub fn public_path(private: &Path) -> PathBuf {
    let mut name = private.as_os_str().to_os_string();
    name.push(".pub");
    PathBuf::from(name)
}

/// A new signing key from 32 bytes of operating-system randomness (`getrandom(2)`).
pub fn generate() -> Result<SigningKey, SignError> {
    let mut seed = [0u8; 32];
    getrandom::fill(&mut seed).map_err(SignError::Random)?;
    let key = SigningKey::from_bytes(&seed);
    seed.fill(0);
    Ok(key)
}

/// Writes `key` to `private` (mode 0600) and its public key to `private.pub`, both created atomically
/// and never over an existing file: if either exists nothing is written, and if the public key
/// cannot be written the new private key is removed again. Returns the public key's path.
pub fn write_key_pair(private: &Path, key: &SigningKey) -> Result<PathBuf, SignError> {
    let public = public_path(private);
    for path in [private, public.as_path()] {
        if std::fs::symlink_metadata(path).is_ok() {
            return Err(SignError::Exists { path: path.to_path_buf() });
        }
    }
    let create = |path: &Path, mode: u32, bytes: &[u8]| {
        create_atomically(path, mode, |out| writeln!(out, "{}", hex(bytes))).map_err(|source| {
            if source.kind() == std::io::ErrorKind::AlreadyExists {
                SignError::Exists { path: path.to_path_buf() }
            } else {
                SignError::Write { path: path.to_path_buf(), source }
            }
        })
    };
    create(private, PRIVATE_KEY_MODE, key.as_bytes())?;
    if let Err(e) = create(&public, PUBLIC_KEY_MODE, key.verifying_key().as_bytes()) {
        let _ = std::fs::remove_file(private);
        return Err(e);
    }
    Ok(public)
}

/// The 32 bytes of a key file (see the module doc for the format).
fn read_key_file(path: &Path, what: &'static str) -> Result<[u8; 32], SignError> {
    let mut text = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(1024).read_to_end(&mut text))
        .map_err(|source| SignError::Read { path: path.to_path_buf(), source })?;
    let bad = || SignError::Format { path: path.to_path_buf(), what };
    let digits = text.strip_suffix(b"\n").unwrap_or(&text);
    if digits.len() != 64 {
        return Err(bad());
    }
    let mut key = [0u8; 32];
    for (byte, pair) in key.iter_mut().zip(digits.chunks_exact(2)) {
        let pair = std::str::from_utf8(pair).map_err(|_| bad())?;
        *byte = u8::from_str_radix(pair, 16).map_err(|_| bad())?;
        if pair.starts_with('+') {
            return Err(bad()); // from_str_radix would take "+f"
        }
    }
    Ok(key)
}

/// Reads a private key file (the seed).
pub fn read_signing_key(path: &Path) -> Result<SigningKey, SignError> {
    let mut seed = read_key_file(path, "private")?;
    let key = SigningKey::from_bytes(&seed);
    seed.fill(0);
    Ok(key)
}

/// Reads a public key file; the bytes must decode to a curve point.
pub fn read_public_key(path: &Path) -> Result<VerifyingKey, SignError> {
    let bytes = read_key_file(path, "public")?;
    VerifyingKey::from_bytes(&bytes).map_err(|_| SignError::BadPoint { path: path.to_path_buf() })
}

/// The envelope of `table`: policy-runtime's header (this key's id, `sequence`, the length), the
/// table, and the Ed25519 signature of both.
pub fn seal(table: &[u8], key: &SigningKey, sequence: u32) -> Result<Vec<u8>, SignError> {
    let id = key_id(key.verifying_key().as_bytes());
    let mut image = header(&id, sequence, table.len()).map_err(SignError::Envelope)?.to_vec();
    image.extend_from_slice(table);
    let signature = key.sign(&image);
    image.extend_from_slice(&signature.to_bytes());
    Ok(image)
}

/// Checks that `image` is an envelope signed by `key` (strict Ed25519) and returns it parsed.
pub fn open<'a>(image: &'a [u8], key: &VerifyingKey) -> Result<Envelope<'a>, SignError> {
    if !is_envelope(image) {
        return Err(SignError::Unsigned);
    }
    let envelope = Envelope::parse(image).map_err(SignError::Envelope)?;
    let expected = key_id(key.as_bytes());
    if envelope.key_id != expected {
        return Err(SignError::WrongKey { found: envelope.key_id, expected });
    }
    key.verify_strict(envelope.signed, &Signature::from_bytes(envelope.signature))
        .map_err(|_| SignError::BadSignature)?;
    Ok(envelope)
}

#[cfg(test)]
mod tests;
