//! Which kernels the products of constant weights take, for the whole process: one switch, the
//! environment variable `GDP_KERNELS` or [`select`] before the first product.
//!
//! Every path computes the same layers; they differ in rounding. The panel kernels (AVX2 and
//! AVX-512) sum each output in the same k-ordered chain of fused multiply-adds, so they agree to the
//! bit with each other; the `gemm` crate blocks its sums otherwise (and picks AVX-512 or AVX2 inside
//! itself, which no switch here changes), and AMX rounds inputs to bf16. Products of more rows than
//! a panel kernel takes, and products of activations by activations (attention), go to the `gemm`
//! crate on every path, but for weights read as f16 from their file on `avx2-f16` and `avx512`,
//! which [`super::f16_rows`] multiplies where they lie.
//!
//! By default (`GDP_KERNELS` unset or `auto`) the widest path the CPU has is taken: AMX, else
//! AVX-512 panels, else AVX2 panels with f16 weights where they are exact, else `gemm` alone.

use std::sync::OnceLock;

/// One way of computing the network's products.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum KernelPath {
    /// Every product by the `gemm` crate (no packed panels, no tiles).
    Gemm,
    /// AVX2 + FMA panels of 16 columns, weights in f32.
    Avx2F32,
    /// AVX2 + FMA panels, weights held as f16 where every value is exactly one (Whisper's), and
    /// weights stored as f16 in their file multiplied there when products have more rows.
    Avx2F16,
    /// AVX-512 panels of 64 columns (`few_rows`), weights in f32, and weights stored as f16 in
    /// their file multiplied there, sixteen lanes wide, when products have more rows.
    Avx512,
    /// AVX-512 panels, and bf16 AMX tiles for the layers that opt in (Whisper's dense layers).
    Amx,
}

impl KernelPath {
    /// Every path, narrowest first.
    pub const ALL: [KernelPath; 5] = [
        KernelPath::Gemm,
        KernelPath::Avx2F32,
        KernelPath::Avx2F16,
        KernelPath::Avx512,
        KernelPath::Amx,
    ];

    /// The name `GDP_KERNELS` takes.
    pub fn name(self) -> &'static str {
        match self {
            KernelPath::Gemm => "gemm",
            KernelPath::Avx2F32 => "avx2-f32",
            KernelPath::Avx2F16 => "avx2-f16",
            KernelPath::Avx512 => "avx512",
            KernelPath::Amx => "amx",
        }
    }

    /// The path named `name` (as [`KernelPath::name`] writes it).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|p| p.name() == name)
    }

    /// `None` where this CPU runs the path, else what it lacks (`"avx512f"`, `"AMX tiles"`, …).
    pub fn missing(self) -> Option<&'static str> {
        match self {
            KernelPath::Gemm => None,
            KernelPath::Avx2F32 | KernelPath::Avx2F16 => {
                (!super::avx2_panels::available()).then_some("AVX2, FMA and F16C")
            }
            KernelPath::Avx512 => (!super::few_rows::available()).then_some("AVX-512F"),
            KernelPath::Amx => {
                if !super::few_rows::available() {
                    Some("AVX-512F")
                } else if !super::amx::cpu_has_tiles() {
                    Some("AMX tiles (AMX-TILE and AMX-BF16, granted by the kernel)")
                } else {
                    None
                }
            }
        }
    }

    /// Whether this CPU runs the path.
    pub fn available(self) -> bool {
        self.missing().is_none()
    }

    /// The widest path this CPU runs.
    pub fn widest() -> Self {
        Self::ALL
            .into_iter()
            .rev()
            .find(|p| p.available())
            .unwrap_or(KernelPath::Gemm)
    }

    /// Every path this CPU runs, and every path it does not with what it lacks.
    pub fn on_this_cpu() -> (Vec<KernelPath>, Vec<(KernelPath, &'static str)>) {
        let (mut run, mut lacking) = (Vec::new(), Vec::new());
        for p in Self::ALL {
            match p.missing() {
                None => run.push(p),
                Some(why) => lacking.push((p, why)),
            }
        }
        (run, lacking)
    }

    /// Whether products take the AVX2 panels ([`super::avx2_panels`]).
    pub(super) fn uses_avx2_panels(self) -> bool {
        matches!(self, KernelPath::Avx2F32 | KernelPath::Avx2F16)
    }

    /// Whether products take the AVX-512 panels ([`super::few_rows`]).
    pub(super) fn uses_avx512_panels(self) -> bool {
        matches!(self, KernelPath::Avx512 | KernelPath::Amx)
    }

    /// Whether panels hold f16 weights where they are exact.
    pub(super) fn allows_f16_panels(self) -> bool {
        self != KernelPath::Avx2F32
    }

    /// The lanes with which products of more rows than the panels take multiply f16 weights where
    /// their file holds them ([`super::f16_rows`]); `None` where `gemm` multiplies an f32 copy:
    /// on `amx`, whose tiles need the f32 copy (and which no CPU here has had since the f16 row
    /// kernel exists to measure it), and on `avx512` where the CPU lacks AVX-512VL (the first
    /// Xeon Phi), which the sixteen-lane kernel needs beside AVX-512F.
    pub(super) fn f16_row_lanes(self) -> Option<super::f16_rows::Lanes> {
        use super::f16_rows::Lanes;
        match self {
            KernelPath::Avx2F16 => Some(Lanes::Avx2),
            KernelPath::Avx512 => Some(Lanes::Avx512).filter(|lanes| lanes.available()),
            KernelPath::Gemm | KernelPath::Avx2F32 | KernelPath::Amx => None,
        }
    }
}

impl std::fmt::Display for KernelPath {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Why a path cannot be selected.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum KernelPathError {
    #[error(
        "GDP_KERNELS={0:?} is not a kernel path (auto, gemm, avx2-f32, avx2-f16, avx512, amx)"
    )]
    UnknownName(String),
    #[error("kernel path {path} needs {lacking}, which this CPU does not have")]
    NotOnThisCpu {
        path: KernelPath,
        lacking: &'static str,
    },
    #[error("kernel path {selected} is already in use by this process; select {wanted} before the first product")]
    AlreadySelected {
        selected: KernelPath,
        wanted: KernelPath,
    },
}

static SELECTED: OnceLock<KernelPath> = OnceLock::new();

/// The path `GDP_KERNELS` names, or the widest where it is unset or `auto`.
fn from_environment() -> Result<KernelPath, KernelPathError> {
    let name = match std::env::var("GDP_KERNELS") {
        Ok(name) if !name.is_empty() && name != "auto" => name,
        _ => return Ok(KernelPath::widest()),
    };
    let path = KernelPath::from_name(&name).ok_or(KernelPathError::UnknownName(name))?;
    match path.missing() {
        None => Ok(path),
        Some(lacking) => Err(KernelPathError::NotOnThisCpu { path, lacking }),
    }
}

/// The path this process computes on, decided at the first product (or by [`select`]). A bad
/// `GDP_KERNELS` is reported once on stderr and the widest path taken: an environment variable
/// must not make a library call fail far from where it was set. Binaries call
/// [`check_environment`] at start to refuse it instead.
pub fn selected() -> KernelPath {
    *SELECTED.get_or_init(|| {
        from_environment().unwrap_or_else(|e| {
            eprintln!("warning: {e}; using {}", KernelPath::widest());
            KernelPath::widest()
        })
    })
}

/// `GDP_KERNELS` as the process will read it: an error naming what is wrong with it.
pub fn check_environment() -> Result<KernelPath, KernelPathError> {
    from_environment()
}

/// Makes every product of this process take `path`. Must come before the first product (or
/// name the path already in use); refused where the CPU lacks the path.
pub fn select(path: KernelPath) -> Result<(), KernelPathError> {
    if let Some(lacking) = path.missing() {
        return Err(KernelPathError::NotOnThisCpu { path, lacking });
    }
    let selected = *SELECTED.get_or_init(|| path);
    if selected == path {
        Ok(())
    } else {
        Err(KernelPathError::AlreadySelected {
            selected,
            wanted: path,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_gemm_runs_everywhere() {
        for p in KernelPath::ALL {
            assert_eq!(KernelPath::from_name(p.name()), Some(p));
        }
        assert_eq!(KernelPath::from_name("avx9"), None);
        assert!(KernelPath::Gemm.available());
        assert!(KernelPath::widest().available());
        // AMX needs the AVX-512 panels beside it; the f16 AVX2 panels exist wherever the f32 ones do.
        assert!(!KernelPath::Amx.available() || KernelPath::Avx512.available());
        assert_eq!(
            KernelPath::Avx2F16.available(),
            KernelPath::Avx2F32.available()
        );
        // A path that multiplies f16 rows does so with lanes this CPU runs.
        for p in KernelPath::ALL.into_iter().filter(|p| p.available()) {
            if let Some(lanes) = p.f16_row_lanes() {
                assert!(lanes.available(), "{p} multiplies f16 rows with {lanes:?}");
            }
        }
    }

    #[test]
    fn a_path_the_cpu_lacks_is_refused_by_name() {
        let (run, lacking) = KernelPath::on_this_cpu();
        assert_eq!(run.len() + lacking.len(), KernelPath::ALL.len());
        for (path, _) in lacking {
            let e = select(path).unwrap_err().to_string();
            assert!(
                e.contains(path.name()) && e.contains("does not have"),
                "{e}"
            );
        }
    }
}
