//! The constants that identify format version 2, the int8 models.

use crate::schema::fnv1a64;

/// The int8 format's version.
pub const VERSION: u16 = 2;

/// Canonical description of format version 2 (`FORMAT.md`, section "int8"); its FNV-1a
/// 64-bit hash is [`SCHEMA_HASH`]. The header, tags and metadata are version 1's.
pub const SCHEMA: &str = "gairl-model/2;\
header:magic=GAIRLMDL,version:u16le=2,reserved:u16le=0,schema:u64le,payload_len:u32le,payload_crc32:u32le;\
payload:env:u8,obs_dim:varint32,n_actions:varint32,\
meta{algorithm:str<=64,trainer_version:str<=64,seed:varint64,iterations:varint64},\
policy:option{hidden:(varint32,varint32),activation:u8,input,hidden_layer*2,final_layer},\
reward:option{window:varint32,filters:(varint32,varint32),conv_activation:u8,hidden:varint32,\
options:varint32,combine:u8,form:u8,input,hidden_layer*3,final_layer};\
input{inv_scale:bytes<f32le>,zp:bytes<i8>};\
hidden_layer{in_zp:bytes<i8>,weights:bytes<i8>,bias:bytes<i32le>,mult:bytes<i32le>,shift:bytes<i8>,zp:bytes<i8>,table:bytes<i8>};\
final_layer{in_zp:bytes<i8>,weights:bytes<i8>,bias:bytes<i32le>,scale:bytes<f32le>};\
tags:version-1;\
arith:acc=i32wrap(bias+sum((x-in_zp)*w)),q=clamp(zp+((acc*mult+2^(30-shift))>>(31-shift)),floor,127),\
floor=relu?zp:-128,tanh|sigmoid:q=table[q+128],final=f32(acc)*scale,x_q=clamp(roundf(x*inv_scale)+zp,-128,127);\
nets:options then gate if options>1, stacked in every tensor";

/// The schema hash stored in every version-2 header.
pub const SCHEMA_HASH: u64 = fnv1a64(SCHEMA.as_bytes());
