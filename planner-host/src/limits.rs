//! Limits of the compact layout that more than one module checks, in a leaf module (it imports nothing
//! from the crate), so that `scenario` can validate against them without importing `mdp`.

/// Largest layer count the compact layout supports: the MDP stores the layer after an action as a `u8`
/// with `u8::MAX` reserved for "not allowed" (`mdp::INVALID`; a const assertion in `mdp` ties the two).
pub const MAX_LAYERS: usize = 250;
