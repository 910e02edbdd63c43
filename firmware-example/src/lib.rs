//! Cortex-M flight-computer example (see issue 4).
