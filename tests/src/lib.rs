//! Host <-> runtime cross-checks live in tests/.
