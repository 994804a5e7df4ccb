//! The device link's frame decoder (`piezogrip_link::Decoder`, `frame`): any byte stream is
//! taken a byte at a time without a panic, by the host's decoder of replies and the device's
//! decoder of commands; and a valid frame with altered bytes is never accepted as a different
//! valid message.
//!
//! The second property is checked on every frame the stream holds that decodes: the message is
//! re-encoded with `piezogrip_link::encode`, then altered — every single bit flip in turn, and
//! the flips the input's tail (the bytes after its last delimiter) spells as (position, mask)
//! pairs — and decoded again: whatever the decoder accepts must encode to the original frame's
//! bytes (the same message; compared by encoding, since a message may hold a NaN).
#![no_main]
use libfuzzer_sys::fuzz_target;
use piezogrip_link::{Command, Decoder, MAX_ENCODED, Reply, encode};
use serde::Serialize;
use serde::de::DeserializeOwned;

fuzz_target!(|data: &[u8]| {
    let commands = stream::<Command>(data);
    let replies = stream::<Reply>(data);
    let tail = data.rsplit(|&b| b == 0).next().unwrap_or(&[]);
    for c in commands.iter().take(4) {
        altered_frames_are_refused(c, tail);
    }
    for r in replies.iter().take(4) {
        altered_frames_are_refused(r, tail);
    }
});

/// Feeds `data` to a decoder; the messages it accepted.
fn stream<T: DeserializeOwned>(data: &[u8]) -> Vec<T> {
    let mut d = Decoder::new();
    let mut accepted = Vec::new();
    for &b in data {
        if let Some(Ok(m)) = d.push::<T>(b) {
            accepted.push(m);
        }
    }
    accepted
}

fn frame<T: Serialize>(msg: &T) -> Vec<u8> {
    let mut out = [0u8; MAX_ENCODED];
    let n = encode(msg, &mut out).expect("a decoded message encodes");
    out[..n].to_vec()
}

fn altered_frames_are_refused<T: Serialize + DeserializeOwned>(msg: &T, tail: &[u8]) {
    let original = frame(msg);
    let check = |altered: &[u8]| {
        if altered == original.as_slice() {
            return;
        }
        let mut d = Decoder::new();
        // The altered bytes, then a delimiter in case the alteration removed the frame's own.
        for &b in altered.iter().chain(std::iter::once(&0)) {
            if let Some(Ok(m)) = d.push::<T>(b) {
                assert_eq!(
                    frame(&m),
                    original,
                    "an altered frame {altered:02x?} was accepted as another message"
                );
            }
        }
    };
    let mut altered = original.clone();
    for i in 0..original.len() {
        for bit in 0..8 {
            altered[i] ^= 1 << bit;
            check(&altered);
            altered[i] ^= 1 << bit;
        }
    }
    let mut altered = original.clone();
    for pair in tail.chunks(2).take(16) {
        let pos = pair[0] as usize % altered.len();
        altered[pos] ^= pair.get(1).copied().unwrap_or(0x01);
    }
    check(&altered);
}
