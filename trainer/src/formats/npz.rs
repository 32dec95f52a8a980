//! NumPy `.npy` and `.npz` files, so demonstrations can be exchanged with Python
//! (Gymnasium, the `imitation` library).
//!
//! `.npy` is a magic string, a version, a Python-dict header (`descr`, `fortran_order`,
//! `shape`) and the raw C-order data. `.npz` is a zip archive of `NAME.npy` members: both
//! stored (`np.savez`) and deflated (`np.savez_compressed`) members are read; members are
//! written stored, with fixed timestamps, so the same arrays always give the same bytes.

use std::collections::BTreeMap;
use std::fmt;
use std::io::{Cursor, Read, Write};
use std::path::{Path, PathBuf};

const MAGIC: &[u8] = b"\x93NUMPY";
/// NumPy pads magic + lengths + header to this many bytes so the data is aligned.
const ALIGN: usize = 64;

/// The elements of an array, in C order.
#[derive(Debug, Clone, PartialEq)]
pub enum NpyData {
    /// `float32`.
    F32(Vec<f32>),
    /// `float64`.
    F64(Vec<f64>),
    /// `int64`.
    I64(Vec<i64>),
    /// `int32`.
    I32(Vec<i32>),
    /// `bool`.
    Bool(Vec<bool>),
    /// `uint8`.
    U8(Vec<u8>),
}

impl NpyData {
    /// Number of elements.
    pub fn len(&self) -> usize {
        match self {
            NpyData::F32(v) => v.len(),
            NpyData::F64(v) => v.len(),
            NpyData::I64(v) => v.len(),
            NpyData::I32(v) => v.len(),
            NpyData::Bool(v) => v.len(),
            NpyData::U8(v) => v.len(),
        }
    }

    /// True when there are no elements.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// NumPy's name for the element type (`float32`, `int64`, ...).
    pub(crate) fn dtype_name(&self) -> &'static str {
        match self {
            NpyData::F32(_) => "float32",
            NpyData::F64(_) => "float64",
            NpyData::I64(_) => "int64",
            NpyData::I32(_) => "int32",
            NpyData::Bool(_) => "bool",
            NpyData::U8(_) => "uint8",
        }
    }

    /// The `descr` written in headers: little-endian, as NumPy writes on x86 and ARM.
    fn descr(&self) -> &'static str {
        match self {
            NpyData::F32(_) => "<f4",
            NpyData::F64(_) => "<f8",
            NpyData::I64(_) => "<i8",
            NpyData::I32(_) => "<i4",
            NpyData::Bool(_) => "|b1",
            NpyData::U8(_) => "|u1",
        }
    }
}

/// An n-dimensional array: its shape and its elements in C (row-major) order.
#[derive(Debug, Clone, PartialEq)]
pub struct NpyArray {
    /// Length along each axis; empty for a scalar (0-d array).
    pub shape: Vec<usize>,
    /// The elements; their count is the product of `shape`.
    pub data: NpyData,
}

impl NpyArray {
    /// An array, checked: the element count must match the shape.
    pub fn new(shape: Vec<usize>, data: NpyData) -> Result<Self, NpyProblem> {
        let array = NpyArray { shape, data };
        array.check()?;
        Ok(array)
    }

    /// Checks that the element count is the product of the shape.
    pub fn check(&self) -> Result<(), NpyProblem> {
        let expected = element_count(&self.shape)?;
        if expected != self.data.len() {
            return Err(NpyProblem::SizeMismatch {
                shape: self.shape.clone(),
                expected,
                found: self.data.len(),
            });
        }
        Ok(())
    }

    /// The elements as `f32`. Float64 is rounded to nearest; integers and bools are
    /// converted (large integers lose precision, as in NumPy's `astype`).
    pub(crate) fn to_f32_vec(&self) -> Vec<f32> {
        match &self.data {
            NpyData::F32(v) => v.clone(),
            NpyData::F64(v) => v.iter().map(|&x| x as f32).collect(),
            NpyData::I64(v) => v.iter().map(|&x| x as f32).collect(),
            NpyData::I32(v) => v.iter().map(|&x| x as f32).collect(),
            NpyData::Bool(v) => v.iter().map(|&x| f32::from(u8::from(x))).collect(),
            NpyData::U8(v) => v.iter().map(|&x| f32::from(x)).collect(),
        }
    }

    /// The elements as `f64` (exact for every type but very large int64).
    pub(crate) fn to_f64_vec(&self) -> Vec<f64> {
        match &self.data {
            NpyData::F32(v) => v.iter().map(|&x| f64::from(x)).collect(),
            NpyData::F64(v) => v.clone(),
            NpyData::I64(v) => v.iter().map(|&x| x as f64).collect(),
            NpyData::I32(v) => v.iter().map(|&x| f64::from(x)).collect(),
            NpyData::Bool(v) => v.iter().map(|&x| f64::from(u8::from(x))).collect(),
            NpyData::U8(v) => v.iter().map(|&x| f64::from(x)).collect(),
        }
    }

    /// The elements as `i64`. Integer and bool types convert exactly; floats are refused
    /// (silently truncating an action index would hide a wrong file).
    pub(crate) fn to_i64_vec(&self) -> Result<Vec<i64>, NpyProblem> {
        match &self.data {
            NpyData::I64(v) => Ok(v.clone()),
            NpyData::I32(v) => Ok(v.iter().map(|&x| i64::from(x)).collect()),
            NpyData::Bool(v) => Ok(v.iter().map(|&x| i64::from(x)).collect()),
            NpyData::U8(v) => Ok(v.iter().map(|&x| i64::from(x)).collect()),
            NpyData::F32(_) | NpyData::F64(_) => Err(NpyProblem::WrongType {
                wanted: "an integer or bool array",
                found: self.data.dtype_name(),
            }),
        }
    }
}

/// What is wrong with one `.npy` file or `.npz` member.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum NpyProblem {
    /// Does not start with `\x93NUMPY`.
    BadMagic,
    /// A format version other than 1.0, 2.0 or 3.0.
    UnsupportedVersion(u8, u8),
    /// Ends before the header or the data does.
    Truncated {
        /// What was being read.
        part: &'static str,
        /// Bytes needed.
        needed: usize,
        /// Bytes there.
        found: usize,
    },
    /// The header dict cannot be understood.
    BadHeader(String),
    /// An element type this reader does not handle.
    UnsupportedDtype(String),
    /// Column-major data, which this reader does not handle.
    FortranOrder,
    /// The element count does not match the shape.
    SizeMismatch {
        /// The shape.
        shape: Vec<usize>,
        /// Elements the shape needs.
        expected: usize,
        /// Elements there.
        found: usize,
    },
    /// The data has bytes after the last element.
    TrailingBytes(usize),
    /// The array needs more bytes than the archive may still inflate to.
    TooLarge {
        /// Bytes the header's shape needs.
        needed: u64,
        /// Bytes left of the limit.
        limit: u64,
    },
    /// A conversion was asked for that the element type does not allow.
    WrongType {
        /// What the caller wanted.
        wanted: &'static str,
        /// The array's type.
        found: &'static str,
    },
}

impl fmt::Display for NpyProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            NpyProblem::BadMagic => write!(f, "not a .npy array (no \\x93NUMPY magic)"),
            NpyProblem::UnsupportedVersion(major, minor) => {
                write!(
                    f,
                    "unsupported .npy format version {major}.{minor} (expected 1.0, 2.0 or 3.0)"
                )
            }
            NpyProblem::Truncated {
                part,
                needed,
                found,
            } => {
                write!(
                    f,
                    "truncated {part}: needs {needed} bytes, only {found} present"
                )
            }
            NpyProblem::BadHeader(why) => write!(f, "bad header: {why}"),
            NpyProblem::UnsupportedDtype(descr) => write!(
                f,
                "unsupported dtype '{descr}' (supported: <f4 <f8 <i4 <i8 |b1 |u1 and big-endian >f4 >f8 >i4 >i8)"
            ),
            NpyProblem::FortranOrder => {
                write!(
                    f,
                    "fortran_order is True; only C-order arrays are supported (save np.ascontiguousarray(a))"
                )
            }
            NpyProblem::SizeMismatch {
                shape,
                expected,
                found,
            } => {
                write!(
                    f,
                    "shape {shape:?} needs {expected} elements but there are {found}"
                )
            }
            NpyProblem::TrailingBytes(n) => write!(f, "{n} unexpected bytes after the data"),
            NpyProblem::TooLarge { needed, limit } => write!(
                f,
                "needs {needed} bytes, more than the {limit} bytes left of the limit on what a .npz may hold"
            ),
            NpyProblem::WrongType { wanted, found } => write!(f, "wanted {wanted}, found {found}"),
        }
    }
}

impl std::error::Error for NpyProblem {}

/// An error reading or writing a `.npy`/`.npz` file, naming the file or member.
#[derive(Debug)]
pub enum NpzError {
    /// The file could not be read or written.
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        message: String,
    },
    /// The file is not a zip archive NumPy could have written.
    Zip {
        /// The file.
        path: PathBuf,
        /// Why.
        message: String,
    },
    /// One array is bad.
    Array {
        /// The file, or the member of an `.npz` (`NAME.npy`).
        member: String,
        /// What is wrong.
        problem: NpyProblem,
    },
    /// The names given to [`write_npz`] cannot be stored.
    BadName(String),
}

impl fmt::Display for NpzError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            NpzError::Io { path, message } => write!(f, "{}: {message}", path.display()),
            NpzError::Zip { path, message } => {
                write!(f, "{}: not a valid .npz archive: {message}", path.display())
            }
            NpzError::Array { member, problem } => write!(f, "{member}: {problem}"),
            NpzError::BadName(why) => write!(f, "cannot write .npz: {why}"),
        }
    }
}

impl std::error::Error for NpzError {}

/// Parses one `.npy` file held in memory.
pub fn parse_npy(bytes: &[u8]) -> Result<NpyArray, NpyProblem> {
    let (header, data) = split_header(bytes)?;
    let (dtype, shape) = parse_header(header)?;
    let count = element_count(&shape)?;
    let needed = count
        .checked_mul(dtype.size())
        .ok_or_else(|| NpyProblem::BadHeader(format!("shape {shape:?} is too large")))?;
    if data.len() < needed {
        return Err(NpyProblem::Truncated {
            part: "data",
            needed,
            found: data.len(),
        });
    }
    if data.len() > needed {
        return Err(NpyProblem::TrailingBytes(data.len() - needed));
    }
    Ok(NpyArray {
        shape,
        data: dtype.decode(data),
    })
}

/// Encodes `array` as a `.npy` file: version 1.0, or 2.0 if the header is too long for 1.0.
pub(crate) fn npy_bytes(array: &NpyArray) -> Result<Vec<u8>, NpyProblem> {
    array.check()?;
    let shape = match array.shape.as_slice() {
        [n] => format!("({n},)"),
        dims => format!(
            "({})",
            dims.iter()
                .map(usize::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    };
    let mut header = format!(
        "{{'descr': '{}', 'fortran_order': False, 'shape': {shape}, }}",
        array.data.descr()
    );
    // Version 1.0 has a 2-byte header length; 2.0, only for very long headers, a 4-byte one.
    let padded_len = |prefix: usize| (prefix + header.len() + 1).next_multiple_of(ALIGN) - prefix;
    let (version, padded) = match padded_len(10) {
        len if len <= usize::from(u16::MAX) => (1u8, len),
        _ => (2u8, padded_len(12)),
    };
    while header.len() + 1 < padded {
        header.push(' ');
    }
    header.push('\n');
    let mut out = Vec::with_capacity(12 + header.len() + array.data.len() * 8);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&[version, 0]);
    if version == 1 {
        // Fits: checked above.
        out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    } else {
        let len = u32::try_from(header.len())
            .map_err(|_| NpyProblem::BadHeader("header too long".into()))?;
        out.extend_from_slice(&len.to_le_bytes());
    }
    out.extend_from_slice(header.as_bytes());
    encode_data(&array.data, &mut out);
    Ok(out)
}

/// Reads a `.npy` file.
pub fn read_npy(path: &Path) -> Result<NpyArray, NpzError> {
    let bytes = std::fs::read(path).map_err(|e| io_error(path, "cannot read", &e))?;
    parse_npy(&bytes).map_err(|problem| NpzError::Array {
        member: path.display().to_string(),
        problem,
    })
}

/// Writes a `.npy` file atomically (temporary file, then rename).
pub fn write_npy(path: &Path, array: &NpyArray) -> Result<(), NpzError> {
    let bytes = npy_bytes(array).map_err(|problem| NpzError::Array {
        member: path.display().to_string(),
        problem,
    })?;
    write_file(path, &bytes)
}

/// Reads every array of an `.npz` archive, keyed by name (the member name without `.npy`,
/// as `np.load` does). Members not ending in `.npy` are skipped. All arrays together may
/// hold at most [`crate::limits::MAX_DATA_BYTES`].
pub fn read_npz(path: &Path) -> Result<BTreeMap<String, NpyArray>, NpzError> {
    let file = std::fs::File::open(path).map_err(|e| io_error(path, "cannot open", &e))?;
    read_archive(
        std::io::BufReader::new(file),
        path,
        crate::limits::MAX_DATA_BYTES,
    )
}

/// [`read_npz`] of an archive held in memory; `path` only names it in errors.
pub(crate) fn parse_npz(bytes: &[u8], path: &Path) -> Result<BTreeMap<String, NpyArray>, NpzError> {
    read_archive(Cursor::new(bytes), path, crate::limits::MAX_DATA_BYTES)
}

/// [`read_npz`] with at most `limit` bytes for all members.
#[cfg(test)]
fn read_npz_limited(path: &Path, limit: u64) -> Result<BTreeMap<String, NpyArray>, NpzError> {
    let file = std::fs::File::open(path).map_err(|e| io_error(path, "cannot open", &e))?;
    read_archive(std::io::BufReader::new(file), path, limit)
}

/// Reads the arrays of the archive `reader` (streamed: each member no further than its
/// header justifies), at most `limit` bytes for all of them.
fn read_archive<R: Read + std::io::Seek>(
    reader: R,
    path: &Path,
    limit: u64,
) -> Result<BTreeMap<String, NpyArray>, NpzError> {
    let zip_error = |e: zip::result::ZipError| NpzError::Zip {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let mut archive = zip::ZipArchive::new(reader).map_err(zip_error)?;
    let mut arrays = BTreeMap::new();
    let mut used = 0u64;
    for i in 0..archive.len() {
        let mut member = archive.by_index(i).map_err(zip_error)?;
        let member_name = member.name().to_string();
        let Some(key) = member_name.strip_suffix(".npy") else {
            continue;
        };
        let declared = member.size();
        let array_error = |problem| NpzError::Array {
            member: format!("{}: {member_name}", path.display()),
            problem,
        };
        let bytes = match read_member(&mut member, declared, limit - used) {
            Ok(b) => b,
            Err(MemberError::Io(e)) => {
                return Err(NpzError::Zip {
                    path: path.to_path_buf(),
                    message: format!("member {member_name}: {e}"),
                });
            }
            Err(MemberError::Array(p)) => return Err(array_error(p)),
        };
        used += bytes.len() as u64;
        arrays.insert(key.to_string(), parse_npy(&bytes).map_err(array_error)?);
    }
    Ok(arrays)
}

/// Why a member could not be read.
enum MemberError {
    Io(std::io::Error),
    Array(NpyProblem),
}

/// The longest `.npy` header read: 1 MiB (NumPy itself refuses headers over 10000 bytes).
const MAX_HEADER: usize = 1 << 20;

/// Reads one `.npy` member of `declared` bytes (the zip's size), no more than its header
/// justifies: magic and header first, then the shape's bytes, if they fit in `limit` and
/// in `declared`. A deflated member can inflate to far more than the archive's size, so
/// nothing is read on trust. What is wrong with the bytes is left to [`parse_npy`].
fn read_member(r: impl Read, declared: u64, limit: u64) -> Result<Vec<u8>, MemberError> {
    let mut r = r.take(declared);
    let mut bytes = Vec::new();
    let mut read_to = |bytes: &mut Vec<u8>, n: usize| {
        let more = n.saturating_sub(bytes.len()) as u64;
        (&mut r)
            .take(more)
            .read_to_end(bytes)
            .map_err(MemberError::Io)
    };
    // Magic, version and header length: at most 12 bytes.
    read_to(&mut bytes, 12)?;
    let Some(header_end) = header_end(&bytes) else {
        return Ok(bytes);
    };
    if header_end > MAX_HEADER {
        return Err(MemberError::Array(NpyProblem::BadHeader(format!(
            "header of {header_end} bytes is longer than {MAX_HEADER}"
        ))));
    }
    read_to(&mut bytes, header_end)?;
    let Ok((header, _)) = split_header(&bytes) else {
        return Ok(bytes);
    };
    let (dtype, shape) = parse_header(header).map_err(MemberError::Array)?;
    let needed = element_count(&shape)
        .ok()
        .and_then(|n| n.checked_mul(dtype.size()))
        .and_then(|n| n.checked_add(header_end))
        .map_or(u64::MAX, |n| n as u64);
    if needed > limit {
        return Err(MemberError::Array(NpyProblem::TooLarge { needed, limit }));
    }
    if declared > needed {
        return Err(MemberError::Array(NpyProblem::TrailingBytes(
            (declared - needed) as usize,
        )));
    }
    // Fits in `usize`: at most `limit`, which fit in memory.
    read_to(&mut bytes, needed as usize)?;
    Ok(bytes)
}

/// Where the header of a `.npy` file starting with `prefix` ends, once the prefix holds
/// the magic, a known version and the header length.
fn header_end(prefix: &[u8]) -> Option<usize> {
    if !prefix.starts_with(MAGIC) {
        return None;
    }
    let len_size = match (prefix.get(6)?, prefix.get(7)?) {
        (1, 0) => 2,
        (2 | 3, 0) => 4,
        _ => return None,
    };
    let len = prefix
        .get(8..8 + len_size)?
        .iter()
        .rev()
        .fold(0usize, |acc, &b| (acc << 8) | usize::from(b));
    (8 + len_size).checked_add(len)
}

/// Writes arrays to an `.npz` archive as `np.savez` does (stored, uncompressed members
/// `NAME.npy`), atomically. Same arrays, same bytes: timestamps are fixed at 1980-01-01.
pub fn write_npz(path: &Path, arrays: &[(&str, &NpyArray)]) -> Result<(), NpzError> {
    let mut names = std::collections::BTreeSet::new();
    for (name, _) in arrays {
        if name.is_empty() || name.contains(['/', '\\']) {
            return Err(NpzError::BadName(format!(
                "array name {name:?} must be non-empty and contain no '/' or '\\'"
            )));
        }
        if !names.insert(*name) {
            return Err(NpzError::BadName(format!(
                "array name {name:?} is given twice"
            )));
        }
    }
    let zip_error = |e: zip::result::ZipError| NpzError::Zip {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let mut writer = zip::ZipWriter::new(Cursor::new(Vec::new()));
    for (name, array) in arrays {
        let member = format!("{name}.npy");
        let bytes = npy_bytes(array).map_err(|problem| NpzError::Array {
            member: format!("{}: {member}", path.display()),
            problem,
        })?;
        let options = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Stored)
            .last_modified_time(zip::DateTime::default())
            .unix_permissions(0o644)
            .large_file(bytes.len() as u64 >= u64::from(u32::MAX));
        writer
            .start_file(member.as_str(), options)
            .map_err(zip_error)?;
        writer.write_all(&bytes).map_err(|e| zip_error(e.into()))?;
    }
    let bytes = writer.finish().map_err(zip_error)?.into_inner();
    write_file(path, &bytes)
}

fn write_file(path: &Path, bytes: &[u8]) -> Result<(), NpzError> {
    crate::formats::fsio::write_atomic(path, bytes).map_err(|e| NpzError::Io {
        path: path.to_path_buf(),
        message: format!("{e:#}"),
    })
}

fn io_error(path: &Path, what: &str, e: &std::io::Error) -> NpzError {
    NpzError::Io {
        path: path.to_path_buf(),
        message: format!("{what}: {e}"),
    }
}

fn element_count(shape: &[usize]) -> Result<usize, NpyProblem> {
    shape
        .iter()
        .try_fold(1usize, |acc, &d| acc.checked_mul(d))
        .ok_or_else(|| NpyProblem::BadHeader(format!("shape {shape:?} is too large")))
}

/// Splits a `.npy` file into its header text and its data bytes.
fn split_header(bytes: &[u8]) -> Result<(&str, &[u8]), NpyProblem> {
    if bytes.len() < MAGIC.len() + 2 || !bytes.starts_with(MAGIC) {
        return Err(NpyProblem::BadMagic);
    }
    let (major, minor) = (bytes[6], bytes[7]);
    let len_size = match (major, minor) {
        (1, 0) => 2,
        (2, 0) | (3, 0) => 4,
        _ => return Err(NpyProblem::UnsupportedVersion(major, minor)),
    };
    let start = 8 + len_size;
    let len_bytes = bytes.get(8..start).ok_or(NpyProblem::Truncated {
        part: "header length",
        needed: start,
        found: bytes.len(),
    })?;
    let header_len = len_bytes
        .iter()
        .rev()
        .fold(0usize, |acc, &b| (acc << 8) | usize::from(b));
    let end = start.saturating_add(header_len);
    let header = bytes.get(start..end).ok_or(NpyProblem::Truncated {
        part: "header",
        needed: end,
        found: bytes.len(),
    })?;
    // 1.0 and 2.0 headers are latin-1, 3.0 UTF-8; NumPy only ever writes ASCII here.
    let header = std::str::from_utf8(header)
        .map_err(|_| NpyProblem::BadHeader("header is not text".into()))?;
    Ok((header, &bytes[end..]))
}

/// Element types this reader decodes, with their byte order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Dtype {
    F32 { big: bool },
    F64 { big: bool },
    I32 { big: bool },
    I64 { big: bool },
    Bool,
    U8,
}

impl Dtype {
    fn parse(descr: &str) -> Result<Dtype, NpyProblem> {
        let unsupported = || NpyProblem::UnsupportedDtype(descr.to_string());
        let (order, kind) = descr.split_at_checked(1).ok_or_else(unsupported)?;
        let big = match order {
            "<" => false,
            ">" => true,
            // '|' means "byte order does not apply": only for one-byte types.
            "|" if matches!(kind, "b1" | "u1") => false,
            _ => return Err(unsupported()),
        };
        Ok(match kind {
            "f4" => Dtype::F32 { big },
            "f8" => Dtype::F64 { big },
            "i4" => Dtype::I32 { big },
            "i8" => Dtype::I64 { big },
            "b1" => Dtype::Bool,
            "u1" => Dtype::U8,
            _ => return Err(unsupported()),
        })
    }

    fn size(self) -> usize {
        match self {
            Dtype::F32 { .. } | Dtype::I32 { .. } => 4,
            Dtype::F64 { .. } | Dtype::I64 { .. } => 8,
            Dtype::Bool | Dtype::U8 => 1,
        }
    }

    /// Decodes `data`, whose length is a multiple of the element size (checked by the caller).
    fn decode(self, data: &[u8]) -> NpyData {
        fn words<const N: usize>(data: &[u8], big: bool) -> impl Iterator<Item = [u8; N]> + '_ {
            data.chunks_exact(N).map(move |c| {
                let mut w = [0u8; N];
                w.copy_from_slice(c);
                if big {
                    w.reverse();
                }
                w
            })
        }
        match self {
            Dtype::F32 { big } => {
                NpyData::F32(words::<4>(data, big).map(f32::from_le_bytes).collect())
            }
            Dtype::F64 { big } => {
                NpyData::F64(words::<8>(data, big).map(f64::from_le_bytes).collect())
            }
            Dtype::I32 { big } => {
                NpyData::I32(words::<4>(data, big).map(i32::from_le_bytes).collect())
            }
            Dtype::I64 { big } => {
                NpyData::I64(words::<8>(data, big).map(i64::from_le_bytes).collect())
            }
            Dtype::Bool => NpyData::Bool(data.iter().map(|&b| b != 0).collect()),
            Dtype::U8 => NpyData::U8(data.to_vec()),
        }
    }
}

fn encode_data(data: &NpyData, out: &mut Vec<u8>) {
    match data {
        NpyData::F32(v) => v
            .iter()
            .for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
        NpyData::F64(v) => v
            .iter()
            .for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
        NpyData::I64(v) => v
            .iter()
            .for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
        NpyData::I32(v) => v
            .iter()
            .for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
        NpyData::Bool(v) => out.extend(v.iter().map(|&b| u8::from(b))),
        NpyData::U8(v) => out.extend_from_slice(v),
    }
}

/// A value in the header dict.
#[derive(Debug, PartialEq)]
enum Value {
    Str(String),
    Bool(bool),
    Tuple(Vec<usize>),
    /// A list, as in a structured dtype's `descr`: kept only to report it clearly.
    List,
}

/// Parses the header dict, e.g. `{'descr': '<f4', 'fortran_order': False, 'shape': (5, 4), }`.
fn parse_header(header: &str) -> Result<(Dtype, Vec<usize>), NpyProblem> {
    let mut p = HeaderParser {
        s: header.trim_end().as_bytes(),
        i: 0,
    };
    let mut fields = BTreeMap::new();
    p.expect(b'{')?;
    loop {
        p.skip_space();
        if p.eat(b'}') {
            break;
        }
        let key = match p.value()? {
            Value::Str(k) => k,
            other => {
                return Err(NpyProblem::BadHeader(format!(
                    "dict key {other:?} is not a string"
                )));
            }
        };
        p.skip_space();
        p.expect(b':')?;
        let value = p.value()?;
        fields.insert(key, value);
        p.skip_space();
        if !p.eat(b',') {
            p.skip_space();
            p.expect(b'}')?;
            break;
        }
    }
    p.skip_space();
    if p.i != p.s.len() {
        return Err(NpyProblem::BadHeader("text after the closing '}'".into()));
    }
    let missing = |k: &str| NpyProblem::BadHeader(format!("missing or malformed '{k}'"));
    let dtype = match fields.get("descr") {
        Some(Value::Str(d)) => Dtype::parse(d)?,
        Some(Value::List) => {
            return Err(NpyProblem::UnsupportedDtype(
                "structured (record) dtype".into(),
            ));
        }
        _ => return Err(missing("descr")),
    };
    match fields.get("fortran_order") {
        Some(Value::Bool(false)) => {}
        Some(Value::Bool(true)) => return Err(NpyProblem::FortranOrder),
        _ => return Err(missing("fortran_order")),
    }
    let shape = match fields.remove("shape") {
        Some(Value::Tuple(s)) => s,
        _ => return Err(missing("shape")),
    };
    Ok((dtype, shape))
}

/// Just enough of a Python literal parser for `.npy` headers.
struct HeaderParser<'a> {
    s: &'a [u8],
    i: usize,
}

impl HeaderParser<'_> {
    fn skip_space(&mut self) {
        while self.s.get(self.i).is_some_and(u8::is_ascii_whitespace) {
            self.i += 1;
        }
    }

    fn eat(&mut self, c: u8) -> bool {
        let hit = self.s.get(self.i) == Some(&c);
        if hit {
            self.i += 1;
        }
        hit
    }

    fn expect(&mut self, c: u8) -> Result<(), NpyProblem> {
        self.skip_space();
        if self.eat(c) {
            Ok(())
        } else {
            Err(NpyProblem::BadHeader(format!(
                "expected '{}' at byte {} of the header",
                char::from(c),
                self.i
            )))
        }
    }

    fn value(&mut self) -> Result<Value, NpyProblem> {
        self.skip_space();
        let rest = &self.s[self.i..];
        match rest.first() {
            Some(&q @ (b'\'' | b'"')) => {
                let len = rest[1..]
                    .iter()
                    .position(|&c| c == q)
                    .ok_or_else(|| NpyProblem::BadHeader("unterminated string".into()))?;
                let text = String::from_utf8_lossy(&rest[1..1 + len]).into_owned();
                self.i += len + 2;
                Ok(Value::Str(text))
            }
            Some(b'(') => {
                self.i += 1;
                self.tuple()
            }
            Some(b'[') => {
                // Skip to the matching ']' (lists nest in structured dtypes).
                let mut depth = 0usize;
                for (k, &c) in rest.iter().enumerate() {
                    depth = match c {
                        b'[' => depth + 1,
                        b']' => depth - 1,
                        _ => depth,
                    };
                    if depth == 0 {
                        self.i += k + 1;
                        return Ok(Value::List);
                    }
                }
                Err(NpyProblem::BadHeader("unterminated list".into()))
            }
            _ if rest.starts_with(b"True") => {
                self.i += 4;
                Ok(Value::Bool(true))
            }
            _ if rest.starts_with(b"False") => {
                self.i += 5;
                Ok(Value::Bool(false))
            }
            _ => Err(NpyProblem::BadHeader(format!(
                "unexpected text at byte {} of the header",
                self.i
            ))),
        }
    }

    /// The rest of a tuple of non-negative integers, after its '('.
    fn tuple(&mut self) -> Result<Value, NpyProblem> {
        let mut dims = Vec::new();
        loop {
            self.skip_space();
            if self.eat(b')') {
                return Ok(Value::Tuple(dims));
            }
            let digits = self.s[self.i..]
                .iter()
                .take_while(|c| c.is_ascii_digit())
                .count();
            let text = std::str::from_utf8(&self.s[self.i..self.i + digits]).unwrap_or("");
            let dim = text.parse::<usize>().map_err(|_| {
                NpyProblem::BadHeader(format!("bad shape entry at byte {} of the header", self.i))
            })?;
            self.i += digits;
            // Python 2 wrote longs as `5L`.
            self.eat(b'L');
            dims.push(dim);
            self.skip_space();
            if !self.eat(b',') {
                self.expect(b')')?;
                return Ok(Value::Tuple(dims));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn data_dir() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data")
    }

    fn temp_dir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("gairl-npz-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    /// A `.npy` file with a hand-written header and raw data.
    fn npy_with_header(header: &str, data: &[u8]) -> Vec<u8> {
        let mut out = MAGIC.to_vec();
        out.extend_from_slice(&[1, 0]);
        out.extend_from_slice(&(header.len() as u16).to_le_bytes());
        out.extend_from_slice(header.as_bytes());
        out.extend_from_slice(data);
        out
    }

    fn sample_arrays() -> Vec<(&'static str, NpyArray)> {
        vec![
            (
                "obs",
                NpyArray::new(
                    vec![2, 3],
                    NpyData::F32(vec![0.5, -1.0, 2.25, 3.0, 1e-7, -0.0]),
                )
                .unwrap(),
            ),
            (
                "acts",
                NpyArray::new(vec![2], NpyData::I64(vec![3, -1])).unwrap(),
            ),
            (
                "dones",
                NpyArray::new(vec![2], NpyData::Bool(vec![false, true])).unwrap(),
            ),
            (
                "returns",
                NpyArray::new(vec![], NpyData::F64(vec![12.5])).unwrap(),
            ),
            (
                "ids",
                NpyArray::new(vec![3], NpyData::I32(vec![i32::MIN, 0, i32::MAX])).unwrap(),
            ),
            (
                "pix",
                NpyArray::new(vec![1, 2], NpyData::U8(vec![0, 255])).unwrap(),
            ),
            (
                "none",
                NpyArray::new(vec![0, 4], NpyData::F32(vec![])).unwrap(),
            ),
        ]
    }

    #[test]
    fn npy_round_trip_and_aligned_header() {
        for (_, a) in sample_arrays() {
            let bytes = npy_bytes(&a).unwrap();
            let header_len = usize::from(u16::from_le_bytes([bytes[8], bytes[9]]));
            assert_eq!((10 + header_len) % ALIGN, 0);
            assert_eq!(bytes[10 + header_len - 1], b'\n');
            assert_eq!(parse_npy(&bytes).unwrap(), a);
        }
    }

    #[test]
    fn header_text_matches_numpy() {
        let a = NpyArray::new(vec![5, 4], NpyData::F32(vec![0.0; 20])).unwrap();
        let bytes = npy_bytes(&a).unwrap();
        let header = std::str::from_utf8(&bytes[10..128]).unwrap();
        assert!(header.starts_with("{'descr': '<f4', 'fortran_order': False, 'shape': (5, 4), }"));
        let one_d = npy_bytes(&NpyArray::new(vec![5], NpyData::I64(vec![0; 5])).unwrap()).unwrap();
        assert!(
            one_d[10..].starts_with(b"{'descr': '<i8', 'fortran_order': False, 'shape': (5,), }")
        );
        let scalar = npy_bytes(&NpyArray::new(vec![], NpyData::Bool(vec![true])).unwrap()).unwrap();
        assert!(
            scalar[10..].starts_with(b"{'descr': '|b1', 'fortran_order': False, 'shape': (), }")
        );
    }

    #[test]
    fn npz_round_trip_is_deterministic() {
        let dir = temp_dir("rt");
        let arrays = sample_arrays();
        let refs: Vec<(&str, &NpyArray)> = arrays.iter().map(|(n, a)| (*n, a)).collect();
        let (p1, p2) = (dir.join("a.npz"), dir.join("b.npz"));
        write_npz(&p1, &refs).unwrap();
        write_npz(&p2, &refs).unwrap();
        assert_eq!(std::fs::read(&p1).unwrap(), std::fs::read(&p2).unwrap());
        let back = read_npz(&p1).unwrap();
        assert_eq!(back.len(), arrays.len());
        for (name, a) in &arrays {
            assert_eq!(&back[*name], a, "{name}");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn npy_file_round_trip() {
        let dir = temp_dir("npy");
        let p = dir.join("x.npy");
        let a = NpyArray::new(vec![3], NpyData::F64(vec![1.0, f64::NAN, f64::INFINITY])).unwrap();
        write_npy(&p, &a).unwrap();
        let back = read_npy(&p).unwrap();
        let v = back.to_f64_vec();
        assert_eq!(v[0], 1.0);
        assert!(v[1].is_nan());
        assert_eq!(v[2], f64::INFINITY);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn hand_built_headers() {
        // Big-endian int32, NumPy 1.x's 16-byte-aligned style, extra spaces, Python 2 longs.
        let data = [0, 0, 0, 1, 0xff, 0xff, 0xff, 0xfe];
        let bytes = npy_with_header(
            "{'descr':'>i4','fortran_order':False,'shape':(2L,)}   \n",
            &data,
        );
        let a = parse_npy(&bytes).unwrap();
        assert_eq!(a.shape, vec![2]);
        assert_eq!(a.data, NpyData::I32(vec![1, -2]));
        // Keys in another order, double quotes, a 2-d shape without trailing comma.
        let bytes = npy_with_header(
            "{\"shape\": (1, 2), \"fortran_order\": False, \"descr\": \"|b1\"}\n",
            &[0, 7],
        );
        assert_eq!(
            parse_npy(&bytes).unwrap().data,
            NpyData::Bool(vec![false, true])
        );
        // Big-endian float64.
        let bytes = npy_with_header(
            "{'descr': '>f8', 'fortran_order': False, 'shape': (), }\n",
            &1.5f64.to_be_bytes(),
        );
        assert_eq!(parse_npy(&bytes).unwrap().data, NpyData::F64(vec![1.5]));
        // Version 2.0: 4-byte header length.
        let header = "{'descr': '<u1', 'fortran_order': False, 'shape': (3,), }\n";
        let mut v2 = MAGIC.to_vec();
        v2.extend_from_slice(&[2, 0]);
        v2.extend_from_slice(&(header.len() as u32).to_le_bytes());
        v2.extend_from_slice(header.as_bytes());
        v2.extend_from_slice(&[1, 2, 3]);
        assert_eq!(parse_npy(&v2).unwrap().data, NpyData::U8(vec![1, 2, 3]));
    }

    #[test]
    fn bad_files_are_reported_clearly() {
        let ok = "{'descr': '<f4', 'fortran_order': False, 'shape': (2,), }\n";
        let cases: Vec<(Vec<u8>, NpyProblem)> = vec![
            (b"PK\x03\x04".to_vec(), NpyProblem::BadMagic),
            (
                b"\x93NUMPY\x04\x00".to_vec(),
                NpyProblem::UnsupportedVersion(4, 0),
            ),
            (
                npy_with_header(ok, &[0; 7]),
                NpyProblem::Truncated {
                    part: "data",
                    needed: 8,
                    found: 7,
                },
            ),
            (npy_with_header(ok, &[0; 9]), NpyProblem::TrailingBytes(1)),
            (
                npy_with_header(
                    "{'descr': '<c8', 'fortran_order': False, 'shape': (1,), }\n",
                    &[0; 8],
                ),
                NpyProblem::UnsupportedDtype("<c8".into()),
            ),
            (
                npy_with_header(
                    "{'descr': '<f4', 'fortran_order': True, 'shape': (1, 1), }\n",
                    &[0; 4],
                ),
                NpyProblem::FortranOrder,
            ),
            (
                npy_with_header(
                    "{'descr': [('a', '<f4')], 'fortran_order': False, 'shape': (1,), }\n",
                    &[0; 4],
                ),
                NpyProblem::UnsupportedDtype("structured (record) dtype".into()),
            ),
        ];
        for (bytes, want) in cases {
            assert_eq!(parse_npy(&bytes).unwrap_err(), want);
        }
        for header in [
            "{'descr': '<f4', 'shape': (2,), }\n",
            "{'descr': '<f4', 'fortran_order': False, 'shape': (-2,), }\n",
            "{'descr': '<f4', 'fortran_order': False, 'shape': (2,)\n",
            "not a dict\n",
        ] {
            let err = parse_npy(&npy_with_header(header, &[0; 8])).unwrap_err();
            assert!(matches!(err, NpyProblem::BadHeader(_)), "{header}: {err}");
        }
        // A header longer than the file.
        let mut short = MAGIC.to_vec();
        short.extend_from_slice(&[1, 0, 200, 0, b'{']);
        assert!(matches!(
            parse_npy(&short).unwrap_err(),
            NpyProblem::Truncated { part: "header", .. }
        ));
        // Huge shapes must not overflow.
        let huge = npy_with_header(
            "{'descr': '<f8', 'fortran_order': False, 'shape': (99999999999, 99999999999), }\n",
            &[],
        );
        assert!(matches!(
            parse_npy(&huge).unwrap_err(),
            NpyProblem::BadHeader(_)
        ));
    }

    #[test]
    fn error_messages_name_the_member() {
        let dir = temp_dir("err");
        let p = dir.join("bad.npz");
        // A zip whose member is not an npy array.
        let mut w = zip::ZipWriter::new(Cursor::new(Vec::new()));
        w.start_file("obs.npy", zip::write::SimpleFileOptions::default())
            .unwrap();
        w.write_all(b"garbage").unwrap();
        std::fs::write(&p, w.finish().unwrap().into_inner()).unwrap();
        let msg = read_npz(&p).unwrap_err().to_string();
        assert!(msg.contains("obs.npy") && msg.contains("magic"), "{msg}");
        std::fs::write(&p, b"not a zip").unwrap();
        let msg = read_npz(&p).unwrap_err().to_string();
        assert!(
            msg.contains("bad.npz") && msg.contains("not a valid .npz"),
            "{msg}"
        );
        let msg = read_npz(&dir.join("missing.npz")).unwrap_err().to_string();
        assert!(
            msg.contains("missing.npz") && msg.contains("cannot open"),
            "{msg}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// An endless reader that counts what was taken from it.
    struct Endless<'a> {
        prefix: &'a [u8],
        taken: u64,
    }

    impl Read for Endless<'_> {
        fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
            for b in buf.iter_mut() {
                *b = self.prefix.get(self.taken as usize).copied().unwrap_or(0);
                self.taken += 1;
            }
            Ok(buf.len())
        }
    }

    fn member(prefix: &[u8], declared: u64, limit: u64) -> (Result<Vec<u8>, MemberError>, u64) {
        let mut r = Endless { prefix, taken: 0 };
        let got = read_member(&mut r, declared, limit);
        (got, r.taken)
    }

    #[test]
    fn members_are_read_no_further_than_their_header_justifies() {
        // A bomb of zeros: no magic, so 12 bytes are enough to refuse it.
        let (got, taken) = member(&[], u64::MAX, 1 << 30);
        assert!(matches!(
            parse_npy(&got.ok().unwrap()),
            Err(NpyProblem::BadMagic)
        ));
        assert!(taken <= 12, "{taken}");
        // A header claiming 8 GB: refused after reading the header only.
        let huge = npy_with_header(
            "{'descr': '<f8', 'fortran_order': False, 'shape': (1000000000,), }\n",
            &[],
        );
        let (got, taken) = member(&huge, u64::MAX, 1 << 30);
        assert!(matches!(
            got,
            Err(MemberError::Array(NpyProblem::TooLarge { .. }))
        ));
        assert!(taken <= huge.len() as u64 + 12, "{taken}");
        // A small array in a member that claims to go on: its trailing bytes are not read.
        let small = npy_with_header(
            "{'descr': '<f4', 'fortran_order': False, 'shape': (2,), }\n",
            &[0; 8],
        );
        let (got, taken) = member(&small, u64::MAX, 1 << 30);
        assert!(matches!(
            got,
            Err(MemberError::Array(NpyProblem::TrailingBytes(_)))
        ));
        assert!(taken <= small.len() as u64, "{taken}");
        // Exactly declared: read whole, and parsed as before.
        let (got, _) = member(&small, small.len() as u64, 1 << 30);
        assert_eq!(parse_npy(&got.ok().unwrap()).unwrap().shape, vec![2]);
        // The zip declares less than the header needs: truncated, never read past.
        let (got, taken) = member(&small, 20, 1 << 30);
        assert!(matches!(
            parse_npy(&got.ok().unwrap()),
            Err(NpyProblem::Truncated { .. })
        ));
        assert!(taken <= 20);
    }

    #[test]
    fn all_members_share_one_limit() {
        let dir = temp_dir("limit");
        let p = dir.join("two.npz");
        let a = NpyArray::new(vec![100], NpyData::F64(vec![0.0; 100])).unwrap();
        write_npz(&p, &[("a", &a), ("b", &a)]).unwrap();
        let one = npy_bytes(&a).unwrap().len() as u64;
        assert_eq!(read_npz_limited(&p, 2 * one).unwrap().len(), 2);
        let err = read_npz_limited(&p, 2 * one - 1).unwrap_err().to_string();
        assert!(err.contains("b.npy") && err.contains("limit"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn writing_refuses_bad_input() {
        let dir = temp_dir("refuse");
        let p = dir.join("x.npz");
        let a = NpyArray::new(vec![1], NpyData::U8(vec![1])).unwrap();
        assert!(matches!(
            write_npz(&p, &[("a", &a), ("a", &a)]),
            Err(NpzError::BadName(_))
        ));
        assert!(matches!(
            write_npz(&p, &[("", &a)]),
            Err(NpzError::BadName(_))
        ));
        assert!(matches!(
            write_npz(&p, &[("a/b", &a)]),
            Err(NpzError::BadName(_))
        ));
        let inconsistent = NpyArray {
            shape: vec![2, 2],
            data: NpyData::U8(vec![1]),
        };
        let err = write_npz(&p, &[("a", &inconsistent)]).unwrap_err();
        assert!(err.to_string().contains("a.npy"), "{err}");
        assert!(!p.exists());
        assert!(NpyArray::new(vec![3], NpyData::F32(vec![1.0])).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn conversions() {
        let a = NpyArray::new(vec![2], NpyData::I32(vec![-3, 7])).unwrap();
        assert_eq!(a.to_i64_vec().unwrap(), vec![-3, 7]);
        assert_eq!(a.to_f32_vec(), vec![-3.0, 7.0]);
        let f = NpyArray::new(vec![1], NpyData::F32(vec![1.0])).unwrap();
        assert!(matches!(f.to_i64_vec(), Err(NpyProblem::WrongType { .. })));
        let b = NpyArray::new(vec![2], NpyData::Bool(vec![true, false])).unwrap();
        assert_eq!(b.to_i64_vec().unwrap(), vec![1, 0]);
    }

    /// Files written by NumPy itself (`tests/data/make_npz.py`).
    #[test]
    fn reads_numpy_savez_and_savez_compressed() {
        for file in ["numpy_savez.npz", "numpy_savez_compressed.npz"] {
            let arrays = read_npz(&data_dir().join(file)).unwrap();
            let names: Vec<&str> = arrays.keys().map(String::as_str).collect();
            assert_eq!(names, ["acts", "dones", "obs", "returns"], "{file}");
            let obs = &arrays["obs"];
            assert_eq!(obs.shape, vec![5, 4]);
            let want: Vec<f32> = (0..20).map(|i| i as f32 * 0.5 - 3.0).collect();
            assert_eq!(obs.data, NpyData::F32(want));
            assert_eq!(arrays["acts"].shape, vec![5]);
            assert_eq!(arrays["acts"].data, NpyData::I64(vec![0, 1, 2, 1, -1]));
            assert_eq!(
                arrays["dones"].data,
                NpyData::Bool(vec![false, false, true, false, true])
            );
            assert_eq!(arrays["returns"].shape, vec![2]);
            assert_eq!(
                arrays["returns"].data,
                NpyData::F64(vec![1.0 / 3.0, -2.5e10])
            );
        }
    }

    /// Writes the fixtures' arrays with this module, for NumPy to check:
    /// `cargo test -p gairl-trainer write_for_numpy -- --ignored`, then
    /// `python3 trainer/tests/data/make_npz.py --check /tmp/gairl_npz_ours.npz`.
    #[test]
    #[ignore]
    fn write_for_numpy() {
        let numpy = read_npz(&data_dir().join("numpy_savez.npz")).unwrap();
        let refs: Vec<(&str, &NpyArray)> = numpy.iter().map(|(n, a)| (n.as_str(), a)).collect();
        write_npz(Path::new("/tmp/gairl_npz_ours.npz"), &refs).unwrap();
        // Every dtype and odd shapes (0-d, empty), to inspect with `np.load` by hand.
        let arrays = sample_arrays();
        let refs: Vec<(&str, &NpyArray)> = arrays.iter().map(|(n, a)| (*n, a)).collect();
        write_npz(Path::new("/tmp/gairl_npz_sample.npz"), &refs).unwrap();
    }

    #[test]
    fn reads_numpy_npy_variants() {
        let be = read_npy(&data_dir().join("numpy_big_endian_i8.npy")).unwrap();
        assert_eq!(be.shape, vec![2, 3]);
        assert_eq!(be.data, NpyData::I64(vec![0, 1, 2, 3, 4, -5]));
        let i32s = read_npy(&data_dir().join("numpy_i4.npy")).unwrap();
        assert_eq!(i32s.to_i64_vec().unwrap(), vec![7, -8, 9]);
        let fortran = read_npy(&data_dir().join("numpy_fortran.npy")).unwrap_err();
        assert!(fortran.to_string().contains("fortran_order"), "{fortran}");
    }
}
