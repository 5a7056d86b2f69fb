//! Open Sound Control 1.0 packets, written: messages with int32, float32 and string arguments, and
//! bundles of them. Enough for the VMC protocol ([`super::vmc`]); nothing is read here.
//!
//! The encoding (OSC 1.0 specification): an address and a type tag string (`,` then one letter per
//! argument), each a NUL-terminated ASCII string padded with NULs to a multiple of 4 bytes; then
//! the arguments, big-endian, strings padded the same way. A bundle is `#bundle`, a 64-bit NTP time
//! tag, and each element prefixed by its size in bytes (int32).

/// One argument of an OSC message.
#[derive(Debug, Clone, PartialEq)]
pub enum OscArg {
    Int(i32),
    Float(f32),
    Str(String),
}

/// An OSC message: an address pattern (`/VMC/Ext/Blend/Val`) and its arguments.
#[derive(Debug, Clone, PartialEq)]
pub struct OscMessage {
    pub address: String,
    pub args: Vec<OscArg>,
}

/// The time tag that means "at once" (NTP 0.000…1).
pub const IMMEDIATELY: u64 = 1;

/// `s` NUL-terminated and NUL-padded to a multiple of 4 bytes. A NUL inside `s` would end the
/// string early for a reader, so it is cut there.
fn push_string(out: &mut Vec<u8>, s: &str) {
    let s = s.split('\0').next().unwrap_or_default();
    out.extend_from_slice(s.as_bytes());
    let padded = (s.len() / 4 + 1) * 4;
    out.resize(out.len() + padded - s.len(), 0);
}

impl OscMessage {
    pub fn new(address: &str, args: Vec<OscArg>) -> Self {
        Self {
            address: address.to_string(),
            args,
        }
    }

    /// The message's bytes.
    pub fn encode(&self) -> Vec<u8> {
        let mut out = Vec::new();
        push_string(&mut out, &self.address);
        let tags: String = std::iter::once(',')
            .chain(self.args.iter().map(|a| match a {
                OscArg::Int(_) => 'i',
                OscArg::Float(_) => 'f',
                OscArg::Str(_) => 's',
            }))
            .collect();
        push_string(&mut out, &tags);
        for arg in &self.args {
            match arg {
                OscArg::Int(v) => out.extend_from_slice(&v.to_be_bytes()),
                OscArg::Float(v) => out.extend_from_slice(&v.to_be_bytes()),
                OscArg::Str(s) => push_string(&mut out, s),
            }
        }
        out
    }
}

/// A bundle of `messages` with `time_tag` (NTP format: seconds since 1900 in the high 32 bits).
pub fn encode_bundle(time_tag: u64, messages: &[OscMessage]) -> Vec<u8> {
    let mut out = Vec::new();
    push_string(&mut out, "#bundle");
    out.extend_from_slice(&time_tag.to_be_bytes());
    for m in messages {
        let bytes = m.encode();
        // An element is at most one UDP datagram (< 64 KiB), far below i32::MAX.
        out.extend_from_slice(&(bytes.len() as i32).to_be_bytes());
        out.extend_from_slice(&bytes);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_match_the_specification_s_examples() {
        // OSC 1.0 specification, "Examples".
        let m = OscMessage::new("/oscillator/4/frequency", vec![OscArg::Float(440.0)]);
        let want: Vec<u8> = b"/oscillator/4/frequency\0,f\0\0"
            .iter()
            .copied()
            .chain([0x43, 0xdc, 0x00, 0x00])
            .collect();
        assert_eq!(m.encode(), want);
        let m = OscMessage::new(
            "/foo",
            vec![
                OscArg::Int(1000),
                OscArg::Int(-1),
                OscArg::Str("hello".into()),
                OscArg::Float(1.234),
                OscArg::Float(5.678),
            ],
        );
        let want: Vec<u8> = [
            &b"/foo\0\0\0\0,iisff\0\0"[..],
            &[0, 0, 3, 0xe8, 0xff, 0xff, 0xff, 0xff],
            b"hello\0\0\0",
            &[0x3f, 0x9d, 0xf3, 0xb6, 0x40, 0xb5, 0xb2, 0x2d],
        ]
        .concat();
        assert_eq!(m.encode(), want);
    }

    #[test]
    fn strings_are_padded_to_four_bytes_with_at_least_one_nul() {
        for (s, len) in [("", 4), ("abc", 4), ("abcd", 8), ("abcde", 8)] {
            let mut out = Vec::new();
            push_string(&mut out, s);
            assert_eq!(out.len(), len, "{s:?}");
            assert_eq!(out[s.len()..], vec![0; len - s.len()][..]);
        }
        let mut out = Vec::new();
        push_string(&mut out, "ab\0cd");
        assert_eq!(out, b"ab\0\0");
    }

    #[test]
    fn a_bundle_is_its_header_time_tag_and_sized_elements() {
        let m = OscMessage::new("/a", vec![]);
        let b = encode_bundle(IMMEDIATELY, std::slice::from_ref(&m));
        let want: Vec<u8> = [
            &b"#bundle\0"[..],
            &[0, 0, 0, 0, 0, 0, 0, 1],
            &[0, 0, 0, 8],
            b"/a\0\0,\0\0\0",
        ]
        .concat();
        assert_eq!(b, want);
    }
}
