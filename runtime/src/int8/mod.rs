//! Format version 2: int8 models (`FORMAT.md`, section "int8"), for parts where float is
//! slow. [`load()`](fn@load) reads them with every version-1 check plus the quantised tensors';
//! [`QPolicyRunner`] and [`QRewardRunner`] evaluate them with `gairl-core`'s int8 kernels
//! ([`gairl_core::int8`]), the functions the trainer's `gairl quantize` evaluates.
//! Version-1 files keep loading with [`crate::load`].

pub mod error;
#[cfg(feature = "golden")]
pub mod golden;
pub mod load;
pub mod runner;
pub mod schema;
pub mod wire;

pub use error::QLoadError;
pub use load::{QModel, QReward, load};
pub use runner::{PaperQPolicyRunner, PaperQRewardRunner, QPolicyRunner, QRewardRunner};
pub use schema::{SCHEMA, SCHEMA_HASH, VERSION};

/// Encodes an int8 payload into a whole version-2 file (header and payload).
#[cfg(feature = "alloc")]
pub fn encode(p: &wire::QPayload<'_>) -> Result<alloc::vec::Vec<u8>, postcard::Error> {
    let payload = postcard::to_allocvec(p)?;
    let mut h =
        crate::header::Header::for_payload(&payload).ok_or(postcard::Error::SerializeBufferFull)?;
    h.version = VERSION;
    h.schema_hash = SCHEMA_HASH;
    let mut out = alloc::vec::Vec::with_capacity(crate::schema::HEADER_LEN + payload.len());
    out.extend_from_slice(&h.to_bytes());
    out.extend_from_slice(&payload);
    Ok(out)
}
