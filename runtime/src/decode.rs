//! The f32 payload's decoder (versions 1, 3, 4 and 5): postcard's rules, written out for exactly
//! the fields of `FORMAT.md`, in file order.
//!
//! serde's generic decoder linked one visitor per struct and sequence into every firmware
//! (about 1.5 KB of code at opt "z"); these few functions read the same bytes with the
//! same results and the same errors (the tests compare them with postcard on every
//! truncation and on damaged bytes of real files). The encoder keeps postcard's
//! serializer and the structs of [`crate::wire`].

use crate::error::DecodeError;
use crate::wire::{Body, Bytes, EnvWire, HeadWire, MetaWire, PolicyWire, RewardWire};

/// The unread rest of a payload, and whether what was read is in canonical form.
pub(crate) struct Reader<'a> {
    rest: &'a [u8],
    redundant: bool,
}

impl<'a> Reader<'a> {
    /// A reader at the start of `bytes`.
    pub(crate) fn new(bytes: &'a [u8]) -> Self {
        Reader {
            rest: bytes,
            redundant: false,
        }
    }

    /// Whether every varint read so far was minimal. Only varints can be longer than they
    /// need (every other field is raw bytes or a one-byte tag), so a payload read to its
    /// end is canonical (the one encoding postcard's serializer writes) exactly when this
    /// holds: a varint is minimal when it is one byte or its last byte is not 0.
    pub(crate) fn is_canonical(&self) -> bool {
        !self.redundant
    }

    /// What has not been read.
    pub(crate) fn rest(&self) -> &'a [u8] {
        self.rest
    }

    /// One raw byte (a `u8` field, a tag).
    fn byte(&mut self) -> Result<u8, DecodeError> {
        let (&b, rest) = self.rest.split_first().ok_or(DecodeError::UnexpectedEnd)?;
        self.rest = rest;
        Ok(b)
    }

    /// An unsigned LEB128 varint of a `bits`-wide type, postcard's way: at most
    /// ceil(bits / 7) bytes, and the last of that many may only hold the bits left over
    /// (no continuation bit, nothing above the type's width): [`DecodeError::BadVarint`]
    /// otherwise.
    fn varint(&mut self, bits: u32) -> Result<u64, DecodeError> {
        let mut out = 0u64;
        let mut shift = 0;
        // `1 << shift`: a multiplication by it is a shift without a library call for a
        // variable 64-bit shift.
        let mut scale = 1u64;
        loop {
            let b = self.byte()?;
            let room = bits - shift;
            if room <= 7 && u32::from(b) >> room != 0 {
                return Err(DecodeError::BadVarint);
            }
            out |= u64::from(b & 0x7f).wrapping_mul(scale);
            if b & 0x80 == 0 {
                self.redundant |= shift > 0 && b == 0;
                return Ok(out);
            }
            shift += 7;
            scale <<= 7;
        }
    }

    fn u32(&mut self) -> Result<u32, DecodeError> {
        self.varint(u32::BITS).map(|v| v as u32)
    }

    fn u64(&mut self) -> Result<u64, DecodeError> {
        self.varint(u64::BITS)
    }

    /// A byte string: its length as a `usize` varint (the target's width, as postcard
    /// reads it), then the bytes, borrowed.
    fn bytes(&mut self) -> Result<&'a [u8], DecodeError> {
        let n = usize::try_from(self.varint(usize::BITS)?).unwrap_or(usize::MAX);
        if n > self.rest.len() {
            return Err(DecodeError::UnexpectedEnd);
        }
        let (b, rest) = self.rest.split_at(n);
        self.rest = rest;
        Ok(b)
    }

    fn str(&mut self) -> Result<&'a str, DecodeError> {
        core::str::from_utf8(self.bytes()?).map_err(|_| DecodeError::BadUtf8)
    }

    /// An option's tag: 0 (none) or 1 (some).
    fn is_some(&mut self) -> Result<bool, DecodeError> {
        match self.byte()? {
            0 => Ok(false),
            1 => Ok(true),
            _ => Err(DecodeError::BadOption),
        }
    }

    /// The whole payload: the environment field (the descriptor of versions 3 to 5 if
    /// `descriptor`, else version 1's tag), then the body every version shares, its policy
    /// with a head of the first `head` variants (0: no head field, categorical; 2:
    /// version 4's; 3: version 5's).
    pub(crate) fn payload(
        &mut self,
        descriptor: bool,
        head: u32,
    ) -> Result<(EnvWire<'a>, Body<'a>), DecodeError> {
        let env = if descriptor {
            self.env_desc()?
        } else {
            EnvWire::Registered(self.byte()?)
        };
        Ok((env, self.body(head)?))
    }

    /// Version 3's environment field: the variant index (a `u32` varint), then its content.
    /// Another index is [`DecodeError::Other`], as postcard reports it.
    fn env_desc(&mut self) -> Result<EnvWire<'a>, DecodeError> {
        match self.u32()? {
            0 => self.byte().map(EnvWire::Registered),
            1 => self.str().map(EnvWire::User),
            _ => Err(DecodeError::Other),
        }
    }

    /// Everything after the environment field.
    fn body(&mut self, head: u32) -> Result<Body<'a>, DecodeError> {
        Ok(Body {
            obs_dim: self.u32()?,
            n_actions: self.u32()?,
            meta: MetaWire {
                algorithm: self.str()?,
                trainer_version: self.str()?,
                seed: self.u64()?,
                iterations: self.u64()?,
            },
            policy: if self.is_some()? {
                Some(self.policy(head)?)
            } else {
                None
            },
            reward: if self.is_some()? {
                Some(self.reward()?)
            } else {
                None
            },
        })
    }

    fn policy(&mut self, head: u32) -> Result<PolicyWire<'a>, DecodeError> {
        Ok(PolicyWire {
            hidden: [self.u32()?, self.u32()?],
            activation: self.byte()?,
            head: if head > 0 {
                self.head(head)?
            } else {
                HeadWire::Categorical
            },
            weights: Bytes(self.bytes()?),
        })
    }

    /// The head of versions 4 and 5: the variant index (a `u32` varint, below
    /// `variants`), then its fields. Another index is [`DecodeError::Other`], as postcard
    /// reports it.
    fn head(&mut self, variants: u32) -> Result<HeadWire<'a>, DecodeError> {
        match self.u32()? {
            i if i >= variants => Err(DecodeError::Other),
            0 => Ok(HeadWire::Categorical),
            1 => Ok(HeadWire::Gaussian {
                action_dim: self.u32()?,
                low: Bytes(self.bytes()?),
                high: Bytes(self.bytes()?),
            }),
            2 => Ok(HeadWire::Options {
                layout: self.byte()?,
                heads: self.u32()?,
            }),
            _ => Err(DecodeError::Other),
        }
    }

    fn reward(&mut self) -> Result<RewardWire<'a>, DecodeError> {
        Ok(RewardWire {
            window: self.u32()?,
            filters: [self.u32()?, self.u32()?],
            conv_activation: self.byte()?,
            hidden: self.u32()?,
            options: self.u32()?,
            combine: self.byte()?,
            form: self.byte()?,
            weights: Bytes(self.bytes()?),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::schema::HEADER_LEN;

    type Decoded<'a> = Result<(EnvWire<'a>, Body<'a>, usize), DecodeError>;

    fn ours(payload: &[u8], v3: bool) -> Decoded<'_> {
        let mut r = Reader::new(payload);
        let (env, body) = r.payload(v3, 0)?;
        Ok((env, body, r.rest().len()))
    }

    fn postcards(payload: &[u8], v3: bool) -> Decoded<'_> {
        let err = |e: postcard::Error| DecodeError::from(e);
        let (env, rest) = if v3 {
            postcard::take_from_bytes::<EnvWire<'_>>(payload).map_err(err)?
        } else {
            let (t, rest) = postcard::take_from_bytes::<u8>(payload).map_err(err)?;
            (EnvWire::Registered(t), rest)
        };
        let (body, rest) = postcard::take_from_bytes::<Body<'_>>(rest).map_err(err)?;
        Ok((env, body, rest.len()))
    }

    /// Bytes before the fuzz corpus's model files: `[control: u8][seed: u64]`.
    const FUZZ_PREFIX: usize = 9;

    /// Real payloads of both versions: (file, where its payload starts, version 3).
    const FILES: [(&[u8], usize, bool); 4] = [
        (
            include_bytes!("../../fixtures/gairl-n4.gairl"),
            HEADER_LEN,
            false,
        ),
        (
            include_bytes!("../../fixtures/cartpole-v0-expert.gairl"),
            HEADER_LEN,
            false,
        ),
        (
            include_bytes!("../fuzz/corpus/load_and_eval/valid-acrobot-v3"),
            FUZZ_PREFIX + HEADER_LEN,
            true,
        ),
        (
            include_bytes!("../fuzz/corpus/load_and_eval/valid-user-env-v3"),
            FUZZ_PREFIX + HEADER_LEN,
            true,
        ),
    ];

    /// Every prefix of real payloads (both versions): the same value or the same error.
    #[test]
    fn truncations_decode_as_postcard_does() {
        for (file, at, v3) in FILES {
            let payload = &file[at..];
            assert!(matches!(ours(payload, v3), Ok((_, _, 0))));
            for n in 0..=payload.len() {
                let p = &payload[..n];
                assert_eq!(ours(p, v3), postcards(p, v3), "prefix {n}");
            }
        }
    }

    /// Each of the first 300 bytes of real payloads replaced by values that break varints,
    /// tags, lengths and UTF-8: the same value or the same error.
    #[test]
    fn damaged_bytes_decode_as_postcard_does() {
        let mut checked = 0;
        for (file, at, v3) in FILES {
            let payload = &file[at..];
            let mut buf = payload.to_vec();
            for at in 0..payload.len().min(300) {
                for v in [0x00, 0x01, 0x02, 0x0f, 0x10, 0x7f, 0x80, 0xc3, 0xff] {
                    buf[at] = v;
                    assert_eq!(ours(&buf, v3), postcards(&buf, v3), "byte {at} = {v:#x}");
                    checked += 1;
                }
                buf[at] = payload[at];
            }
        }
        assert!(checked > 4000);
    }

    /// A varint is flagged exactly when postcard's serializer would write it shorter.
    #[test]
    fn redundant_varints_are_flagged() {
        let mut buf = [0u8; 12];
        let edges = (0..64).flat_map(|b| [(1u64 << b) - 1, 1u64 << b, (1u64 << b) + 1]);
        for v in edges.chain([0, u64::MAX]) {
            let n = postcard::to_slice(&v, &mut buf).unwrap().len();
            let mut r = Reader::new(&buf[..n]);
            assert_eq!((r.u64(), r.is_canonical()), (Ok(v), true), "{v:#x}");
            if n < 10 {
                // The same value with one more, empty, 7-bit group.
                buf[n - 1] |= 0x80;
                buf[n] = 0;
                let mut r = Reader::new(&buf[..=n]);
                assert_eq!((r.u64(), r.is_canonical()), (Ok(v), false), "{v:#x}");
            }
        }
    }

    /// Varints at each width's limits, as postcard reads them.
    #[test]
    fn varint_edges_are_postcards() {
        let cases: [&[u8]; 8] = [
            &[0xff, 0xff, 0xff, 0xff, 0x0f],
            &[0xff, 0xff, 0xff, 0xff, 0x10],
            &[0x80, 0x80, 0x80, 0x80, 0x80, 0x01],
            &[0xff; 9],
            &[0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0x01],
            &[0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0x02],
            &[0x80, 0x00],
            &[],
        ];
        for c in cases {
            let pc32 = postcard::take_from_bytes::<u32>(c).map(|v| v.0);
            assert_eq!(
                Reader::new(c).u32(),
                pc32.map_err(DecodeError::from),
                "{c:x?}"
            );
            let pc64 = postcard::take_from_bytes::<u64>(c).map(|v| v.0);
            assert_eq!(
                Reader::new(c).u64(),
                pc64.map_err(DecodeError::from),
                "{c:x?}"
            );
        }
    }
}
