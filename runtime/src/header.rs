//! The fixed 28-byte header in front of the postcard payload.
//!
//! | offset | size | field | value |
//! |---|---|---|---|
//! | 0 | 8 | magic | `b"GAIRLMDL"` |
//! | 8 | 2 | version | `u16` LE, 1 |
//! | 10 | 2 | reserved | `u16` LE, 0 |
//! | 12 | 8 | schema hash | `u64` LE, [`SCHEMA_HASH`] |
//! | 20 | 4 | payload length | `u32` LE, bytes after the header |
//! | 24 | 4 | payload CRC-32 | `u32` LE, [`crate::crc::crc32`] of the payload |

use crate::crc::crc32;
use crate::error::LoadError;
use crate::schema::{
    HEADER_LEN, MAGIC, SCHEMA_HASH, SCHEMA_V3_HASH, SCHEMA_V4_HASH, SCHEMA_V5_HASH, VERSION,
    VERSION_ENV, VERSION_GAUSSIAN, VERSION_OPTIONS,
};

/// The f32 format versions and their schema hashes; a file naming another version is
/// checked as version 1 (and refused as [`LoadError::UnsupportedVersion`]).
const F32_SCHEMAS: [(u16, u64); 4] = [
    (VERSION, SCHEMA_HASH),
    (VERSION_ENV, SCHEMA_V3_HASH),
    (VERSION_GAUSSIAN, SCHEMA_V4_HASH),
    (VERSION_OPTIONS, SCHEMA_V5_HASH),
];

/// The header fields of a model file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Header {
    /// Format version.
    pub version: u16,
    /// Must be 0 in version 1.
    pub reserved: u16,
    /// Hash of the payload schema.
    pub schema_hash: u64,
    /// Bytes of payload after the header.
    pub payload_len: u32,
    /// CRC-32 of the payload.
    pub payload_crc: u32,
}

/// `N` bytes at `at` (the caller has checked the length).
fn field<const N: usize>(bytes: &[u8], at: usize) -> [u8; N] {
    bytes
        .get(at..at + N)
        .and_then(|s| s.try_into().ok())
        .unwrap_or([0; N])
}

impl Header {
    /// The header a version-1 writer puts before `payload`.
    pub fn for_payload(payload: &[u8]) -> Option<Header> {
        Header::for_payload_as(payload, VERSION, SCHEMA_HASH)
    }

    /// The header a writer of format `version` with schema hash `schema_hash` puts before
    /// `payload`.
    pub fn for_payload_as(payload: &[u8], version: u16, schema_hash: u64) -> Option<Header> {
        Some(Header {
            version,
            reserved: 0,
            schema_hash,
            payload_len: u32::try_from(payload.len()).ok()?,
            payload_crc: crc32(payload),
        })
    }

    /// The 28 header bytes.
    pub fn to_bytes(&self) -> [u8; HEADER_LEN] {
        let mut out = [0u8; HEADER_LEN];
        let parts: [&[u8]; 6] = [
            &MAGIC,
            &self.version.to_le_bytes(),
            &self.reserved.to_le_bytes(),
            &self.schema_hash.to_le_bytes(),
            &self.payload_len.to_le_bytes(),
            &self.payload_crc.to_le_bytes(),
        ];
        let mut at = 0;
        for p in parts {
            if let Some(dst) = out.get_mut(at..at + p.len()) {
                dst.copy_from_slice(p);
            }
            at += p.len();
        }
        out
    }

    /// Reads and checks the header of an f32 model (version 1, 3, 4 or 5) alone, in this
    /// order: length, magic, version, reserved field, the version's schema hash. The
    /// payload length and checksum are read but not checked (see [`Header::payload`]).
    /// Another version is refused naming the newest f32 version, 5.
    pub fn parse(bytes: &[u8]) -> Result<Header, LoadError> {
        // One reading of the header, with the schema hash of the version it names (a
        // short or foreign file fails the same checks, in the same order, either way).
        // A table, not a `match`: one loop for every version (less code in firmware).
        let named = u16::from_le_bytes(field(bytes, 8));
        let (version, hash) = F32_SCHEMAS
            .iter()
            .find(|s| s.0 == named)
            .map_or(F32_SCHEMAS[0], |s| *s);
        match Header::parse_as(bytes, version, hash) {
            Err(LoadError::UnsupportedVersion { found, .. }) => {
                Err(LoadError::UnsupportedVersion {
                    found,
                    supported: VERSION_OPTIONS,
                })
            }
            other => other,
        }
    }

    /// [`Header::parse`] for a reader of format `version` with schema hash `schema_hash`
    /// (the int8 format's reader, [`crate::int8`], is version 2).
    pub fn parse_as(bytes: &[u8], version: u16, schema_hash: u64) -> Result<Header, LoadError> {
        if bytes.len() < HEADER_LEN {
            return Err(LoadError::Truncated {
                needed: HEADER_LEN as u64,
                got: bytes.len() as u64,
            });
        }
        if field::<8>(bytes, 0) != MAGIC {
            return Err(LoadError::BadMagic);
        }
        let h = Header {
            version: u16::from_le_bytes(field(bytes, 8)),
            reserved: u16::from_le_bytes(field(bytes, 10)),
            schema_hash: u64::from_le_bytes(field(bytes, 12)),
            payload_len: u32::from_le_bytes(field(bytes, 20)),
            payload_crc: u32::from_le_bytes(field(bytes, 24)),
        };
        if h.version != version {
            return Err(LoadError::UnsupportedVersion {
                found: h.version,
                supported: version,
            });
        }
        if h.reserved != 0 {
            return Err(LoadError::Reserved(h.reserved));
        }
        if h.schema_hash != schema_hash {
            return Err(LoadError::SchemaMismatch {
                found: h.schema_hash,
                expected: schema_hash,
            });
        }
        Ok(h)
    }

    /// The payload of `bytes` (a whole file) once its length and CRC-32 match the header.
    pub fn payload<'a>(&self, bytes: &'a [u8]) -> Result<&'a [u8], LoadError> {
        let payload = bytes.get(HEADER_LEN..).unwrap_or(&[]);
        let want = u64::from(self.payload_len);
        let got = payload.len() as u64;
        if got < want {
            return Err(LoadError::Truncated {
                needed: want + HEADER_LEN as u64,
                got: got + HEADER_LEN as u64,
            });
        }
        if got > want {
            return Err(LoadError::TrailingBytes { extra: got - want });
        }
        let computed = crc32(payload);
        if computed != self.payload_crc {
            return Err(LoadError::Checksum {
                stored: self.payload_crc,
                computed,
            });
        }
        Ok(payload)
    }
}
