//! Binary PLY as the mesh-input tests write it by hand (independently of `mesh::ply_write`):
//! the header's format keyword and each number's bytes in the file's byte order.

/// The `format` keyword of a binary PLY, big- or little-endian.
pub fn encoding(big: bool) -> &'static str {
    if big {
        "binary_big_endian"
    } else {
        "binary_little_endian"
    }
}

/// A number's little-endian bytes `le`, in the file's byte order (big-endian is the reverse).
pub fn ordered<const N: usize>(mut le: [u8; N], big: bool) -> [u8; N] {
    if big {
        le.reverse();
    }
    le
}
