//! Band-limited sample-rate conversion: a Kaiser-windowed sinc kernel, evaluated from a finely
//! sampled table (any ratio, one code path), with the cut-off below the lower Nyquist frequency.

use rayon::prelude::*;

/// Zero crossings of the sinc on each side of the kernel centre.
const ZERO_CROSSINGS: usize = 24;
/// Table entries per zero crossing (linear interpolation between them).
const TABLE_STEPS: usize = 512;
/// Kaiser β: about 80 dB stop-band attenuation.
const KAISER_BETA: f64 = 8.6;
/// Pass band as a fraction of the lower Nyquist frequency; the rest is the transition band.
const ROLLOFF: f64 = 0.94;

fn bessel_i0(x: f64) -> f64 {
    let (mut sum, mut term, mut k) = (1.0, 1.0, 1.0);
    while term > 1e-12 * sum {
        term *= (x / (2.0 * k)) * (x / (2.0 * k));
        sum += term;
        k += 1.0;
    }
    sum
}

/// `g(u) = sinc(u) · kaiser(u / ZC)` for u in zero crossings, `[ZC · STEPS + 2]` entries.
fn kernel_table() -> Vec<f64> {
    let n = ZERO_CROSSINGS * TABLE_STEPS;
    let norm = bessel_i0(KAISER_BETA);
    (0..n + 2)
        .map(|j| {
            let u = j as f64 / TABLE_STEPS as f64;
            if u >= ZERO_CROSSINGS as f64 {
                return 0.0;
            }
            let sinc = if j == 0 {
                1.0
            } else {
                (std::f64::consts::PI * u).sin() / (std::f64::consts::PI * u)
            };
            let r = u / ZERO_CROSSINGS as f64;
            sinc * bessel_i0(KAISER_BETA * (1.0 - r * r).sqrt()) / norm
        })
        .collect()
}

/// The conversion from one rate to another: the kernel table and where output samples fall.
#[derive(Debug, Clone)]
pub struct Resampler {
    ratio: f64,
    /// In units of the input Nyquist frequency.
    cutoff: f64,
    /// Input samples on each side of an output sample's centre.
    half_width: f64,
    table: Vec<f64>,
}

impl Resampler {
    pub fn new(from_hz: u32, to_hz: u32) -> Self {
        let ratio = to_hz as f64 / from_hz as f64;
        let cutoff = ROLLOFF * ratio.min(1.0);
        Self {
            ratio,
            cutoff,
            half_width: ZERO_CROSSINGS as f64 / cutoff,
            table: kernel_table(),
        }
    }

    /// Output samples for `len` input samples: `round(len · to/from)`.
    pub fn output_len(&self, len: usize) -> usize {
        (len as f64 * self.ratio).round() as usize
    }

    /// The input samples output `n` reads: `first..=last`, before clamping to the input.
    fn span(&self, n: usize) -> (isize, isize) {
        let t = n as f64 / self.ratio;
        (
            (t - self.half_width).ceil() as isize,
            (t + self.half_width).floor() as isize,
        )
    }

    /// Output sample `n` of an input of `len` samples, of which `input` holds those from index `offset` on.
    fn output(&self, input: &[f32], offset: usize, len: usize, n: usize) -> f32 {
        let t = n as f64 / self.ratio; // output sample n in input-sample time
        let (first, last) = self.span(n);
        let (first, last) = (first.max(0), last.min(len as isize - 1));
        let mut acc = 0.0f64;
        for k in first..=last {
            let u = (t - k as f64).abs() * self.cutoff * TABLE_STEPS as f64;
            let j = u as usize;
            let frac = u - j as f64;
            let g = self.table[j] + (self.table[j + 1] - self.table[j]) * frac;
            acc += input[k as usize - offset] as f64 * g;
        }
        (acc * self.cutoff) as f32
    }
}

/// Resamples `input` from `from_hz` to `to_hz`; the output has `round(len · to/from)` samples.
/// Frequencies above `ROLLOFF` × the lower of the two Nyquist frequencies are removed.
pub fn resample(input: &[f32], from_hz: u32, to_hz: u32) -> Vec<f32> {
    if from_hz == to_hz || input.is_empty() {
        return input.to_vec();
    }
    let r = Resampler::new(from_hz, to_hz);
    (0..r.output_len(input.len()))
        .into_par_iter()
        .map(|n| r.output(input, 0, input.len(), n))
        .collect()
}

/// [`resample`] over a stream: push input in chunks of any size, get each output sample once the
/// input it reads has arrived — the same numbers as resampling the whole input at once.
#[derive(Debug, Clone)]
pub struct StreamResampler {
    /// `None` when the rates are equal.
    resampler: Option<Resampler>,
    buffer: Vec<f32>,
    /// Absolute index of `buffer[0]`.
    offset: usize,
    received: usize,
    next: usize,
}

impl StreamResampler {
    pub fn new(from_hz: u32, to_hz: u32) -> Self {
        Self {
            resampler: (from_hz != to_hz).then(|| Resampler::new(from_hz, to_hz)),
            buffer: Vec::new(),
            offset: 0,
            received: 0,
            next: 0,
        }
    }

    /// Input samples an output waits for beyond its own time (the kernel's half width).
    pub fn lookahead_input_samples(&self) -> f64 {
        self.resampler.as_ref().map_or(0.0, |r| r.half_width)
    }

    pub fn push(&mut self, samples: &[f32]) -> Vec<f32> {
        let Some(r) = &self.resampler else {
            self.received += samples.len();
            return samples.to_vec();
        };
        self.buffer.extend_from_slice(samples);
        self.received += samples.len();
        let mut out = Vec::new();
        while r.span(self.next).1 < self.received as isize {
            out.push(r.output(&self.buffer, self.offset, self.received, self.next));
            self.next += 1;
        }
        // Keep what the next output reads from on.
        let keep_from = (r.span(self.next).0.max(0) as usize)
            .clamp(self.offset, self.offset + self.buffer.len());
        self.buffer.drain(..keep_from - self.offset);
        self.offset = keep_from;
        out
    }

    /// The outputs still owed at the end of the input.
    pub fn finish(&mut self) -> Vec<f32> {
        let Some(r) = &self.resampler else {
            return Vec::new();
        };
        let total = r.output_len(self.received);
        let out = (self.next..total)
            .map(|n| r.output(&self.buffer, self.offset, self.received, n))
            .collect();
        self.next = total;
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tone(freq_hz: f64, rate_hz: u32, secs: f64) -> Vec<f32> {
        (0..(rate_hz as f64 * secs) as usize)
            .map(|i| {
                (2.0 * std::f64::consts::PI * freq_hz * i as f64 / rate_hz as f64).sin() as f32
            })
            .collect()
    }

    /// RMS over the middle half (away from the edges).
    fn rms_mid(x: &[f32]) -> f64 {
        let mid = &x[x.len() / 4..3 * x.len() / 4];
        (mid.iter().map(|&v| v as f64 * v as f64).sum::<f64>() / mid.len() as f64).sqrt()
    }

    #[test]
    fn a_tone_below_8_khz_keeps_its_amplitude_and_one_above_is_removed() {
        for rate in [44_100, 48_000, 22_050, 192_000] {
            let kept = resample(&tone(1_000.0, rate, 0.5), rate, 16_000);
            assert_eq!(kept.len(), 8_000);
            let gain = rms_mid(&kept) / std::f64::consts::FRAC_1_SQRT_2;
            assert!(
                (gain - 1.0).abs() < 0.005,
                "{rate} Hz: 1 kHz tone gain {gain}"
            );
            let near = resample(&tone(6_000.0, rate, 0.5), rate, 16_000);
            assert!(
                (rms_mid(&near) / std::f64::consts::FRAC_1_SQRT_2 - 1.0).abs() < 0.01,
                "{rate} Hz: 6 kHz tone attenuated"
            );
        }
        for rate in [44_100, 48_000, 192_000] {
            let removed = resample(&tone(10_000.0, rate, 0.5), rate, 16_000);
            let db = 20.0 * (rms_mid(&removed) / std::f64::consts::FRAC_1_SQRT_2).log10();
            assert!(
                db < -60.0,
                "{rate} Hz: a 10 kHz tone survives at {db:.1} dB"
            );
        }
    }

    #[test]
    fn streaming_in_any_chunks_gives_the_offline_samples() {
        for (from, to) in [(44_100, 16_000), (8_000, 16_000), (16_000, 16_000)] {
            let input = tone(440.0, from, 0.3);
            let offline = resample(&input, from, to);
            for chunk in [1usize, 7, 500, 100_000] {
                let mut s = StreamResampler::new(from, to);
                let mut out: Vec<f32> = input.chunks(chunk).flat_map(|c| s.push(c)).collect();
                out.extend(s.finish());
                assert_eq!(
                    out.len(),
                    offline.len(),
                    "{from} → {to} Hz in chunks of {chunk}"
                );
                let differ = out.iter().zip(&offline).filter(|(a, b)| a != b).count();
                assert_eq!(
                    differ, 0,
                    "{from} → {to} Hz in chunks of {chunk}: {differ} samples differ"
                );
                assert!(
                    s.buffer.len() < 2 * s.lookahead_input_samples() as usize + chunk + 2,
                    "bounded buffer"
                );
            }
        }
    }

    #[test]
    fn upsampling_8_khz_keeps_the_tone_and_adds_no_images() {
        let up = resample(&tone(1_000.0, 8_000, 0.5), 8_000, 16_000);
        assert_eq!(up.len(), 8_000);
        let reference = tone(1_000.0, 16_000, 0.5);
        let err = up[2_000..6_000]
            .iter()
            .zip(&reference[2_000..6_000])
            .map(|(a, b)| (a - b).abs())
            .fold(0.0f32, f32::max);
        assert!(err < 1e-3, "max deviation from the ideal 16 kHz tone {err}");
    }
}
