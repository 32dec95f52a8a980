//! CRC-32 (IEEE 802.3, the one of zlib, PNG and Ethernet) over the payload.
//!
//! Parameters: reflected polynomial `0xEDB88320`, initial value `0xFFFFFFFF`, input and
//! output reflected, final XOR `0xFFFFFFFF`. The check value of `b"123456789"` is
//! `0xCBF43926`.
//!
//! A 16-entry table (one nibble at a time) costs 64 bytes of flash instead of the 1 KiB of
//! the byte-wise table; a model is checked once at load, so the speed is plenty.

/// The reflected IEEE polynomial.
const POLY: u32 = 0xEDB8_8320;

/// The CRC register after shifting in each possible nibble, built at compile time.
const NIBBLE_TABLE: [u32; 16] = {
    let mut t = [0u32; 16];
    let mut i = 0;
    while i < 16 {
        let mut c = i as u32;
        let mut k = 0;
        while k < 4 {
            c = if c & 1 == 1 { (c >> 1) ^ POLY } else { c >> 1 };
            k += 1;
        }
        t[i] = c;
        i += 1;
    }
    t
};

/// The CRC-32 of `data`.
pub fn crc32(data: &[u8]) -> u32 {
    let mut c = !0u32;
    for &b in data {
        c ^= u32::from(b);
        // Low nibble first: the register is reflected.
        c = (c >> 4) ^ NIBBLE_TABLE[(c & 0xF) as usize];
        c = (c >> 4) ^ NIBBLE_TABLE[(c & 0xF) as usize];
    }
    !c
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The textbook bit-at-a-time definition, to check the table against.
    fn bitwise(data: &[u8]) -> u32 {
        let mut c = !0u32;
        for &b in data {
            c ^= u32::from(b);
            for _ in 0..8 {
                c = if c & 1 == 1 { (c >> 1) ^ POLY } else { c >> 1 };
            }
        }
        !c
    }

    #[test]
    fn standard_check_value() {
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        assert_eq!(crc32(b""), 0);
        // zlib.crc32(b"The quick brown fox jumps over the lazy dog")
        assert_eq!(
            crc32(b"The quick brown fox jumps over the lazy dog"),
            0x414F_A339
        );
    }

    #[test]
    fn table_matches_bitwise_definition() {
        let data: [u8; 300] = core::array::from_fn(|i| (i as u8).wrapping_mul(151) ^ 0x5A);
        for n in [0, 1, 2, 7, 64, 300] {
            assert_eq!(crc32(&data[..n]), bitwise(&data[..n]));
        }
    }
}
