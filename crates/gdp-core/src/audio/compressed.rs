//! MP3, AAC in MP4/M4A, and Ogg Vorbis, decoded by symphonia (pure Rust): the formats most
//! recordings people have come in. WAV and FLAC stay with hound and claxon (bit-exact as before).
//!
//! Ogg Opus is recognised and refused by name: symphonia has no Opus decoder, and the pure-Rust
//! ones are not maintained; `ffmpeg -i in.opus out.wav` converts it.

use symphonia::core::audio::SampleBuffer;
use symphonia::core::codecs::{DecoderOptions, CODEC_TYPE_NULL};
use symphonia::core::errors::Error as SymphoniaError;
use symphonia::core::formats::FormatOptions;
use symphonia::core::io::MediaSourceStream;
use symphonia::core::meta::MetadataOptions;
use symphonia::core::probe::Hint;

/// Interleaved samples in [-1, 1], channel count, sample rate.
pub(super) type Decoded = (Vec<f32>, u16, u32);

/// Whether `bytes` start like a file of a compressed format (MP3 with or without an ID3 tag, MP4/M4A,
/// Ogg): the container is sniffed, never the file name.
pub(super) fn looks_compressed(bytes: &[u8]) -> bool {
    let mp3_frame = bytes.len() >= 2 && bytes[0] == 0xff && bytes[1] & 0xe0 == 0xe0;
    bytes.starts_with(b"ID3")
        || mp3_frame
        || bytes.starts_with(b"OggS")
        || bytes.get(4..8) == Some(b"ftyp".as_slice())
}

/// An Ogg stream whose first packet is Opus's header.
fn is_ogg_opus(bytes: &[u8]) -> bool {
    bytes.starts_with(b"OggS") && bytes.windows(8).take(200).any(|w| w == b"OpusHead")
}

/// Decodes the first audio track of `bytes`; an error says what is wrong, in words. A panic inside
/// the decoders (none found by the property tests, but they are not ours) becomes an error too.
pub(super) fn decode(bytes: Vec<u8>) -> Result<Decoded, String> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| decode_unguarded(bytes)))
        .unwrap_or_else(|_| Err("the decoder failed on this file (corrupt data)".into()))
}

fn decode_unguarded(bytes: Vec<u8>) -> Result<Decoded, String> {
    if is_ogg_opus(&bytes) {
        return Err(
            "Ogg Opus is not supported (no maintained pure-Rust Opus decoder); convert it: ffmpeg -i IN.opus OUT.wav"
                .into(),
        );
    }
    let source = MediaSourceStream::new(Box::new(std::io::Cursor::new(bytes)), Default::default());
    let probed = symphonia::default::get_probe()
        .format(
            &Hint::new(),
            source,
            &FormatOptions::default(),
            &MetadataOptions::default(),
        )
        .map_err(|e| format!("not a WAV, FLAC, MP3, M4A/AAC or Ogg Vorbis file ({e})"))?;
    let mut format = probed.format;
    let track = format
        .tracks()
        .iter()
        .find(|t| t.codec_params.codec != CODEC_TYPE_NULL)
        .ok_or("the file holds no audio track")?;
    let track_id = track.id;
    let params = track.codec_params.clone();
    let mut decoder = symphonia::default::get_codecs()
        .make(&params, &DecoderOptions::default())
        .map_err(|e| format!("its audio codec is not supported ({e})"))?;
    let mut rate = params.sample_rate;
    let mut channels = params.channels.map(|c| c.count());
    let mut out = Vec::new();
    let mut buffer: Option<SampleBuffer<f32>> = None;
    loop {
        let packet = match format.next_packet() {
            Ok(p) => p,
            // The end of the stream (symphonia reports it as an unexpected EOF).
            Err(SymphoniaError::IoError(e)) if e.kind() == std::io::ErrorKind::UnexpectedEof => {
                break
            }
            Err(e) => return Err(format!("corrupt after {} samples: {e}", out.len())),
        };
        if packet.track_id() != track_id {
            continue;
        }
        let decoded = match decoder.decode(&packet) {
            Ok(d) => d,
            // A damaged packet: decoders resynchronise on the next one, as players do.
            Err(SymphoniaError::DecodeError(_)) => continue,
            Err(e) => return Err(format!("corrupt after {} samples: {e}", out.len())),
        };
        let spec = *decoded.spec();
        rate.get_or_insert(spec.rate);
        channels.get_or_insert(spec.channels.count());
        let buffer = match &mut buffer {
            Some(b) if b.capacity() >= decoded.capacity() * spec.channels.count() => b,
            slot => slot.insert(SampleBuffer::new(decoded.capacity() as u64, spec)),
        };
        buffer.copy_interleaved_ref(decoded);
        out.extend_from_slice(buffer.samples());
    }
    let (Some(rate), Some(channels)) = (rate, channels) else {
        return Err("no audio could be decoded".into());
    };
    if out.is_empty() {
        return Err("no audio could be decoded".into());
    }
    let channels = u16::try_from(channels).map_err(|_| format!("{channels} channels"))?;
    Ok((out, channels, rate))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn containers_are_sniffed_and_garbage_is_an_error_not_a_panic() {
        assert!(looks_compressed(b"ID3\x04\0\0\0\0\0\0"));
        assert!(looks_compressed(&[0xff, 0xfb, 0x90, 0x00]));
        assert!(looks_compressed(b"OggS\0\x02"));
        assert!(looks_compressed(b"\0\0\0\x20ftypM4A "));
        assert!(!looks_compressed(b"RIFF\0\0\0\0WAVE"));
        assert!(!looks_compressed(b"fLaC"));
        for bytes in [
            b"ID3\x04\0\0\0\0\0\0garbage".to_vec(),
            b"OggS\0\x02\0\0".to_vec(),
            b"\0\0\0\x20ftypM4A \0\0\0\0".to_vec(),
            vec![0xff, 0xfb, 0x90, 0x00, 1, 2, 3],
        ] {
            assert!(decode(bytes).is_err());
        }
        let opus = [b"OggS\0\x02".as_slice(), &[0; 22], b"OpusHead\x01\x01"].concat();
        assert!(decode(opus).unwrap_err().contains("Opus"));
    }
}
