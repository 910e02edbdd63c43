//! Signed tables: Ed25519 verification of an uplinked envelope and the anti-rollback rule.
//!
//! The envelope layout is policy-runtime's ([`policy_runtime::envelope`], spec
//! `policy-runtime/signed-envelope.md`); this module adds the cryptography the runtime leaves out:
//!
//! - [`verify`]: parse the envelope, pick the configured key whose [`key_id`] the envelope names, and
//!   check the signature with ed25519-dalek's **`verify_strict`** over every byte before the
//!   signature (magic, version, key id, sequence, length, table). `verify_strict` is RFC 8032
//!   verification plus: `S` must be canonical (`S < ℓ`), the signature's `R` must re-encode to the
//!   bytes sent (so no non-canonical `R`), and neither `R` nor the public key may be of small order
//!   (the "weak key" forgeries). The public keys themselves come from the firmware, not the link.
//! - [`check_sequence`]: a verified table's sequence must be **strictly above** the active table's
//!   (so neither an older table nor a resend of the active one can be activated).
//! - [`KeyPolicy`] and [`accept`]: with no key configured, raw tables are accepted (and envelopes
//!   refused: their signature cannot be checked); with keys, only a verified envelope is.
//!
//! The inner table is **not** decoded here: after `verify` the caller loads [`Verified::table`]
//! with `AnyPolicy::from_bytes` (the slot validation: either table version), exactly like a raw table.
//!
//! Costs on the Cortex-M4F (flash, instructions, stack) are in the README, measured with the
//! `verify-bench` binary (`src/bin/verify_bench.rs`). This module itself never indexes or panics;
//! ed25519-dalek keeps one bounds check in its NAF lookup that its construction makes unreachable, so
//! unlike policy-runtime the verifier is not in the link-time no-panic check. Verification needs about
//! 8.4 KB of stack (README): call it where little else is on the stack.

use core::fmt;

use ed25519_dalek::{Signature, VerifyingKey};
use policy_runtime::envelope::{is_envelope, key_id, Envelope, EnvelopeError, KEY_ID_LEN, PUBLIC_KEY_LEN};

/// An Ed25519 public key the flight computer trusts (RFC 8032 encoding, 32 bytes), typically a
/// constant compiled into the image: `PublicKey::new(*include_bytes!(...))`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PublicKey(pub [u8; PUBLIC_KEY_LEN]);

impl PublicKey {
    /// The key with these bytes (not yet checked: a key that is not a valid point fails every
    /// verification with [`SignatureError::BadKey`]).
    pub const fn new(bytes: [u8; PUBLIC_KEY_LEN]) -> Self {
        PublicKey(bytes)
    }

    /// Its key id, as envelopes name it.
    pub fn id(&self) -> [u8; KEY_ID_LEN] {
        key_id(&self.0)
    }
}

/// Which images the flight computer accepts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KeyPolicy<'k> {
    /// No key configured: a raw table image is accepted as it is (its CRC and the table rules still
    /// apply); an envelope is refused ([`SignatureError::NoKeyConfigured`]).
    Unsigned,
    /// Keys configured: only an envelope signed by one of them is accepted; a raw table is refused
    /// ([`SignatureError::Unsigned`]).
    Signed(&'k [PublicKey]),
}

impl<'k> KeyPolicy<'k> {
    /// [`KeyPolicy::Unsigned`] for an empty key list, else [`KeyPolicy::Signed`].
    pub const fn from_keys(keys: &'k [PublicKey]) -> Self {
        if keys.is_empty() {
            KeyPolicy::Unsigned
        } else {
            KeyPolicy::Signed(keys)
        }
    }
}

/// A verified envelope: its table is the one the key holder signed, with this sequence number.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Verified<'a> {
    /// The inner table image (still to be loaded and validated with `AnyPolicy::from_bytes`).
    pub table: &'a [u8],
    /// The signed sequence number, for [`check_sequence`].
    pub sequence: u32,
    /// Id of the key that signed it.
    pub key_id: [u8; KEY_ID_LEN],
}

/// What [`accept`] let through.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Accepted<'a> {
    /// A raw table, under [`KeyPolicy::Unsigned`]: no sequence number.
    Unsigned(&'a [u8]),
    /// A verified envelope, under [`KeyPolicy::Signed`].
    Signed(Verified<'a>),
}

impl<'a> Accepted<'a> {
    /// The table image to load.
    pub fn table(&self) -> &'a [u8] {
        match self {
            Accepted::Unsigned(table) => table,
            Accepted::Signed(v) => v.table,
        }
    }
}

/// Why an image was refused before its table was even looked at.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum SignatureError {
    /// The image is not a well-formed envelope (truncated, bad magic or version, trailing bytes).
    Envelope(EnvelopeError),
    /// A raw (unsigned) table while keys are configured.
    Unsigned,
    /// An envelope while no key is configured: its signature cannot be checked.
    NoKeyConfigured,
    /// The envelope names a key id that no configured key has.
    UnknownKey([u8; KEY_ID_LEN]),
    /// The configured key with that id is not a valid Ed25519 point.
    BadKey,
    /// The signature does not verify (`verify_strict`): tampered bytes, another key, a forgery.
    BadSignature,
    /// A verified table whose sequence is not above the active table's (anti-rollback).
    Rollback {
        /// The new table's sequence.
        new: u32,
        /// The active table's sequence.
        active: u32,
    },
}

impl fmt::Display for SignatureError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Envelope(e) => write!(f, "{e}"),
            Self::Unsigned => f.write_str("unsigned table, but a signature is required"),
            Self::NoKeyConfigured => f.write_str("signed envelope, but no key is configured to check it"),
            Self::UnknownKey(id) => {
                f.write_str("signed by an unknown key ")?;
                id.iter().try_for_each(|b| write!(f, "{b:02x}"))
            }
            Self::BadKey => f.write_str("the configured public key is not a valid Ed25519 key"),
            Self::BadSignature => f.write_str("signature does not verify"),
            Self::Rollback { new, active } => {
                write!(f, "sequence {new} is not above the active table's {active} (rollback)")
            }
        }
    }
}

impl core::error::Error for SignatureError {}

impl From<EnvelopeError> for SignatureError {
    fn from(e: EnvelopeError) -> Self {
        SignatureError::Envelope(e)
    }
}

/// Verifies an envelope against the trusted `keys` (see the module doc). The key is chosen by the
/// envelope's key id; if several configured keys share that id, each is tried.
pub fn verify<'a>(image: &'a [u8], keys: &[PublicKey]) -> Result<Verified<'a>, SignatureError> {
    #[cfg(test)]
    tests::VERIFICATIONS.with(|n| n.set(n.get() + 1));
    let envelope = Envelope::parse(image)?;
    let signature = Signature::from_bytes(envelope.signature);
    let mut result = Err(SignatureError::UnknownKey(envelope.key_id));
    for key in keys.iter().filter(|k| k.id() == envelope.key_id) {
        result = match VerifyingKey::from_bytes(&key.0) {
            Err(_) => Err(SignatureError::BadKey),
            Ok(vk) => match vk.verify_strict(envelope.signed, &signature) {
                Ok(()) => {
                    return Ok(Verified { table: envelope.table, sequence: envelope.sequence, key_id: envelope.key_id })
                }
                Err(_) => Err(SignatureError::BadSignature),
            },
        };
    }
    result
}

/// The anti-rollback rule: a new table's sequence must be strictly above the active one's.
pub fn check_sequence(new: u32, active: u32) -> Result<(), SignatureError> {
    if new > active {
        Ok(())
    } else {
        Err(SignatureError::Rollback { new, active })
    }
}

/// Applies `policy` to a received image: a raw table or a verified envelope, whichever the policy
/// allows (the sequence check stays the caller's, who knows the active table).
pub fn accept<'a>(image: &'a [u8], policy: KeyPolicy<'_>) -> Result<Accepted<'a>, SignatureError> {
    match (policy, is_envelope(image)) {
        (KeyPolicy::Unsigned, false) => Ok(Accepted::Unsigned(image)),
        (KeyPolicy::Unsigned, true) => Err(SignatureError::NoKeyConfigured),
        (KeyPolicy::Signed(_), false) => Err(SignatureError::Unsigned),
        (KeyPolicy::Signed(keys), true) => verify(image, keys).map(Accepted::Signed),
    }
}

#[cfg(test)]
pub(crate) mod tests;
