//! Framing: `COBS([VERSION][postcard][CRC-32 LE]) 0x00`, and a byte-at-a-time [`Decoder`].

use crate::VERSION;
use crate::message::LinkError;
use crc::{CRC_32_ISO_HDLC, Crc};
use serde::Serialize;
use serde::de::DeserializeOwned;

const CRC: Crc<u32> = Crc::<u32>::new(&CRC_32_ISO_HDLC);

/// Largest frame before COBS, bytes: version + message + CRC. Every message fits (the largest,
/// a `ConfigureController`, is at most 1 + 1 + 99 + 4 = 105 bytes; a `Burst` about 65).
pub const MAX_FRAME: usize = 128;
/// Largest frame on the wire: COBS adds one byte per 254 and the delimiter one more.
pub const MAX_ENCODED: usize = MAX_FRAME + MAX_FRAME / 254 + 2;

/// Encodes `msg` as one frame into `out` (at least [`MAX_ENCODED`] bytes), returning the number
/// of bytes written, delimiter included. `Err(BadFrame)` if the message or `out` is too large.
pub fn encode<T: Serialize>(msg: &T, out: &mut [u8]) -> Result<usize, LinkError> {
    let mut raw = [0u8; MAX_FRAME];
    raw[0] = VERSION;
    let n = postcard::to_slice(msg, &mut raw[1..MAX_FRAME - 4])
        .map_err(|_| LinkError::BadFrame)?
        .len();
    let crc = CRC.checksum(&raw[..1 + n]);
    raw[1 + n..5 + n].copy_from_slice(&crc.to_le_bytes());
    let len = 5 + n;
    if out.len() < cobs::max_encoding_length(len) + 1 {
        return Err(LinkError::BadFrame);
    }
    let m = cobs::encode(&raw[..len], out);
    out[m] = 0;
    Ok(m + 1)
}

/// Reassembles frames from a byte stream. Bytes between delimiters are buffered; a delimiter
/// ends a frame, which is then checked (framing, CRC, version, message) and either returned or
/// reported as the [`LinkError`] it is. Empty frames (repeated delimiters) are ignored; an
/// over-long frame is dropped to its delimiter and reported once as `BadFrame`.
#[derive(Clone, Debug)]
pub struct Decoder {
    buf: [u8; MAX_ENCODED],
    len: usize,
    overflow: bool,
    errors: u32,
}

impl Default for Decoder {
    fn default() -> Self {
        Self::new()
    }
}

impl Decoder {
    /// An empty decoder.
    pub const fn new() -> Self {
        Self {
            buf: [0; MAX_ENCODED],
            len: 0,
            overflow: false,
            errors: 0,
        }
    }

    /// Frames rejected so far (wrapping).
    pub fn errors(&self) -> u32 {
        self.errors
    }

    /// Takes one byte; at a delimiter, returns the frame's message or why it was rejected.
    pub fn push<T: DeserializeOwned>(&mut self, byte: u8) -> Option<Result<T, LinkError>> {
        if byte != 0 {
            if self.len < self.buf.len() {
                self.buf[self.len] = byte;
                self.len += 1;
            } else {
                self.overflow = true;
            }
            return None;
        }
        let (len, overflow) = (self.len, self.overflow);
        self.len = 0;
        self.overflow = false;
        if len == 0 && !overflow {
            return None;
        }
        let r = if overflow {
            Err(LinkError::BadFrame)
        } else {
            check(&mut self.buf[..len])
        };
        if r.is_err() {
            self.errors = self.errors.wrapping_add(1);
        }
        Some(r)
    }
}

fn check<T: DeserializeOwned>(frame: &mut [u8]) -> Result<T, LinkError> {
    let n = cobs::decode_in_place(frame).map_err(|_| LinkError::BadFrame)?;
    if !(5..=MAX_FRAME).contains(&n) {
        return Err(LinkError::BadFrame);
    }
    let (body, tail) = frame[..n].split_at(n - 4);
    let got = u32::from_le_bytes([tail[0], tail[1], tail[2], tail[3]]);
    if CRC.checksum(body) != got {
        return Err(LinkError::BadCrc);
    }
    if body[0] != VERSION {
        return Err(LinkError::UnknownVersion(body[0]));
    }
    match postcard::take_from_bytes::<T>(&body[1..]) {
        Ok((msg, [])) => Ok(msg),
        _ => Err(LinkError::BadFrame),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::message::{Command, Sample};
    use std::vec;
    use std::vec::Vec;

    fn frame(cmd: &Command) -> ([u8; MAX_ENCODED], usize) {
        let mut out = [0u8; MAX_ENCODED];
        let n = encode(cmd, &mut out).unwrap();
        (out, n)
    }

    #[test]
    fn a_frame_round_trips_and_has_one_delimiter() {
        let cmd = Command::Sample(Sample {
            strain_gauge: 2.5,
            pvdf: Some(0.0),
            now_us: 0,
        });
        let (out, n) = frame(&cmd);
        assert_eq!(out[..n].iter().filter(|&&b| b == 0).count(), 1);
        assert_eq!(out[n - 1], 0);
        let mut d = Decoder::new();
        let got: Vec<_> = out[..n]
            .iter()
            .filter_map(|&b| d.push::<Command>(b))
            .collect();
        assert_eq!(got, vec![Ok(cmd)]);
    }

    #[test]
    fn another_version_with_a_good_crc_is_named() {
        // Build a frame by hand with version 7 and a correct CRC.
        let mut raw = [0u8; 16];
        raw[0] = 7;
        let n = postcard::to_slice(&Command::Tare, &mut raw[1..12])
            .unwrap()
            .len();
        let crc = CRC.checksum(&raw[..1 + n]);
        raw[1 + n..5 + n].copy_from_slice(&crc.to_le_bytes());
        let mut out = [0u8; 32];
        let m = cobs::encode(&raw[..5 + n], &mut out);
        let mut d = Decoder::new();
        let mut r = None;
        for &b in out[..m].iter().chain([0u8].iter()) {
            r = d.push::<Command>(b).or(r);
        }
        assert_eq!(r, Some(Err(LinkError::UnknownVersion(7))));
    }

    #[test]
    fn a_flipped_bit_is_a_crc_error_and_an_overlong_frame_a_bad_frame() {
        let (mut out, n) = frame(&Command::Release);
        out[1] ^= 0x10;
        let mut d = Decoder::new();
        let r: Vec<_> = out[..n]
            .iter()
            .filter_map(|&b| d.push::<Command>(b))
            .collect();
        assert!(matches!(
            r[..],
            [Err(LinkError::BadCrc)] | [Err(LinkError::BadFrame)]
        ));
        let mut d = Decoder::new();
        for _ in 0..(MAX_ENCODED + 10) {
            assert_eq!(d.push::<Command>(1), None);
        }
        assert_eq!(d.push::<Command>(0), Some(Err(LinkError::BadFrame)));
        assert_eq!(d.errors(), 1);
    }
}
