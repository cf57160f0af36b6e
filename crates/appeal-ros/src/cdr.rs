//! CDR with the 4-byte encapsulation header ROS 2 puts in front of every serialized message.
//!
//! ROS 2 (rmw over DDS, rosbag2, zenoh's rmw) carries plain (XCDR1) CDR: a header whose first two
//! bytes name the representation (`00 01` CDR little endian, `00 00` CDR big endian) and whose
//! last two are options, then the body, aligned relative to the start of the body. The body is
//! written and read by `cdr-encoding`; the header and the trailing-data check are ours.
//! One leniency comes from `cdr-encoding`: a string whose last byte is not NUL is accepted (its
//! last byte dropped), where rosbags rejects it.

use crate::RosMessage;
use byteorder::{BigEndian, LittleEndian};
use thiserror::Error;

/// Length of the encapsulation header.
pub const ENCAPSULATION_LEN: usize = 4;
/// Representation identifier of CDR little endian (`CDR_LE`), what ROS 2 writes on x86 and ARM.
pub const CDR_LE: [u8; 2] = [0x00, 0x01];
/// Representation identifier of CDR big endian (`CDR_BE`).
pub const CDR_BE: [u8; 2] = [0x00, 0x00];

/// DDS senders may pad a message to a multiple of 4 bytes; rosbags and rmw accept up to 3 bytes
/// after the body, and so do we. More is an error.
const MAX_PADDING: usize = 3;

/// The byte order of an encoded message.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ByteOrder {
    Little,
    Big,
}

/// Why a message could not be encoded or decoded.
#[derive(Debug, Error)]
pub enum CdrError {
    #[error(
        "CDR message of {len} bytes is too short for the {ENCAPSULATION_LEN}-byte encapsulation header"
    )]
    TooShort { len: usize },
    #[error(
        "unsupported CDR encapsulation {0:02x?}: expected CDR little endian [00, 01] or big endian [00, 00]"
    )]
    BadEncapsulation([u8; 2]),
    #[error(
        "{count} bytes after the end of a {type_name} message (at most {MAX_PADDING} bytes of padding allowed)"
    )]
    TrailingBytes {
        type_name: &'static str,
        count: usize,
    },
    #[error("invalid CDR data for {type_name}: {source}")]
    Invalid {
        type_name: &'static str,
        #[source]
        source: cdr_encoding::Error,
    },
    #[error("could not encode {type_name} as CDR: {source}")]
    Encode {
        type_name: &'static str,
        #[source]
        source: cdr_encoding::Error,
    },
}

/// Encodes a message as CDR little endian with its encapsulation header, as ROS 2 sends it.
///
/// No padding is appended (rosbags does not either). Sequences and strings must have fewer than
/// 2³² elements, as in ROS 2 itself.
pub fn encode<M: RosMessage>(msg: &M) -> Result<Vec<u8>, CdrError> {
    encode_with(msg, ByteOrder::Little)
}

/// Encodes a message in the given byte order.
pub fn encode_with<M: RosMessage>(msg: &M, order: ByteOrder) -> Result<Vec<u8>, CdrError> {
    let (id, body) = match order {
        ByteOrder::Little => (CDR_LE, cdr_encoding::to_vec::<M, LittleEndian>(msg)),
        ByteOrder::Big => (CDR_BE, cdr_encoding::to_vec::<M, BigEndian>(msg)),
    };
    let body = body.map_err(|source| CdrError::Encode {
        type_name: M::TYPE_NAME,
        source,
    })?;
    let mut out = Vec::with_capacity(ENCAPSULATION_LEN + body.len());
    out.extend_from_slice(&id);
    out.extend_from_slice(&[0, 0]);
    out.extend_from_slice(&body);
    Ok(out)
}

/// The byte order a message's encapsulation header announces.
pub fn byte_order(bytes: &[u8]) -> Result<ByteOrder, CdrError> {
    if bytes.len() < ENCAPSULATION_LEN {
        return Err(CdrError::TooShort { len: bytes.len() });
    }
    match [bytes[0], bytes[1]] {
        CDR_LE => Ok(ByteOrder::Little),
        CDR_BE => Ok(ByteOrder::Big),
        other => Err(CdrError::BadEncapsulation(other)),
    }
}

/// Decodes a message encoded with its encapsulation header (either byte order).
pub fn decode<M: RosMessage>(bytes: &[u8]) -> Result<M, CdrError> {
    let order = byte_order(bytes)?;
    let body = &bytes[ENCAPSULATION_LEN..];
    let decoded = match order {
        ByteOrder::Little => cdr_encoding::from_bytes::<M, LittleEndian>(body),
        ByteOrder::Big => cdr_encoding::from_bytes::<M, BigEndian>(body),
    };
    let (msg, used) = decoded.map_err(|source| CdrError::Invalid {
        type_name: M::TYPE_NAME,
        source,
    })?;
    let rest = body.len().saturating_sub(used);
    if rest > MAX_PADDING {
        return Err(CdrError::TrailingBytes {
            type_name: M::TYPE_NAME,
            count: rest,
        });
    }
    Ok(msg)
}
