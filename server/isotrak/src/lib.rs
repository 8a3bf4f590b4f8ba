//! Polhemus 3SPACE ISOTRAK II support (in progress).
