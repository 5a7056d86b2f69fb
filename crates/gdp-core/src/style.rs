//! `Style`: the speaking-style condition, a one-hot over the model's training subjects or a convex
//! blend of them.

use crate::error::{GdpError, Result};

/// Weights over the S training subjects: each ≥ 0, summing to 1.
#[derive(Debug, Clone, PartialEq)]
pub struct Style {
    weights: Vec<f32>,
}

const SUM_TOLERANCE: f32 = 1e-4;

impl Style {
    /// The one-hot of subject `index` among `num_subjects`.
    pub fn one_hot(index: usize, num_subjects: usize) -> Result<Self> {
        if index >= num_subjects {
            return Err(GdpError::Style(format!(
                "subject index {index} is out of range: the model knows {num_subjects} subjects (0..{})",
                num_subjects.saturating_sub(1)
            )));
        }
        let mut weights = vec![0.0; num_subjects];
        weights[index] = 1.0;
        Ok(Self { weights })
    }

    /// The one-hot of the subject called `name`.
    pub fn by_name(name: &str, subject_names: &[String]) -> Result<Self> {
        let index = subject_names
            .iter()
            .position(|s| s == name)
            .ok_or_else(|| {
                GdpError::Style(format!(
                    "unknown subject `{name}`; the model knows: {}",
                    subject_names.join(", ")
                ))
            })?;
        Self::one_hot(index, subject_names.len())
    }

    /// A convex blend: every weight finite and ≥ 0, summing to 1 (within 1e-4; then renormalised).
    pub fn blend(weights: Vec<f32>) -> Result<Self> {
        if weights.is_empty() {
            return Err(GdpError::Style("a blend needs at least one weight".into()));
        }
        if let Some(w) = weights.iter().find(|w| !w.is_finite() || **w < 0.0) {
            return Err(GdpError::Style(format!(
                "blend weights must be finite and ≥ 0, got {w}"
            )));
        }
        let sum: f32 = weights.iter().sum();
        if (sum - 1.0).abs() > SUM_TOLERANCE {
            return Err(GdpError::Style(format!(
                "blend weights must sum to 1, they sum to {sum}"
            )));
        }
        Ok(Self {
            weights: weights.iter().map(|w| w / sum).collect(),
        })
    }

    /// Parses a command-line style: a subject name (`F1`), an index (`3`), or a blend
    /// `NAME=WEIGHT,NAME=WEIGHT` whose weights sum to 1 (`F1=0.5,M2=0.5`).
    pub fn parse(spec: &str, subject_names: &[String]) -> Result<Self> {
        let spec = spec.trim();
        if spec.contains('=') {
            let mut weights = vec![0.0f32; subject_names.len()];
            for part in spec.split(',') {
                let (name, weight) = part.split_once('=').ok_or_else(|| {
                    GdpError::Style(format!("`{part}` in blend `{spec}` is not NAME=WEIGHT"))
                })?;
                let index = Self::by_name(name.trim(), subject_names)?.dominant_subject();
                let weight: f32 = weight.trim().parse().map_err(|_| {
                    GdpError::Style(format!("weight `{weight}` for `{name}` is not a number"))
                })?;
                weights[index] += weight;
            }
            return Self::blend(weights);
        }
        if let Some(index) = spec
            .parse::<usize>()
            .ok()
            .filter(|_| !subject_names.iter().any(|s| s == spec))
        {
            return Self::one_hot(index, subject_names.len());
        }
        Self::by_name(spec, subject_names)
    }

    /// Checks that the style fits a model with `num_subjects` subjects.
    pub fn check_len(&self, num_subjects: usize) -> Result<()> {
        if self.weights.len() != num_subjects {
            return Err(GdpError::Style(format!(
                "style has {} weights but the model was trained on {num_subjects} subjects",
                self.weights.len()
            )));
        }
        Ok(())
    }

    /// `[S]`
    pub fn weights(&self) -> &[f32] {
        &self.weights
    }

    /// The subject with the largest weight.
    pub fn dominant_subject(&self) -> usize {
        self.weights.iter().enumerate().fold(
            0,
            |best, (i, &w)| if w > self.weights[best] { i } else { best },
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names() -> Vec<String> {
        ["F1", "M1", "F2"].map(String::from).to_vec()
    }

    #[test]
    fn parses_names_indices_and_blends() {
        assert_eq!(
            Style::parse("M1", &names()).unwrap().weights(),
            &[0.0, 1.0, 0.0]
        );
        assert_eq!(
            Style::parse("2", &names()).unwrap().weights(),
            &[0.0, 0.0, 1.0]
        );
        assert_eq!(
            Style::parse("F1=0.25, F2=0.75", &names())
                .unwrap()
                .weights(),
            &[0.25, 0.0, 0.75]
        );
    }

    #[test]
    fn rejects_bad_styles_with_reasons() {
        let err = |s: &str| Style::parse(s, &names()).unwrap_err().to_string();
        assert!(err("X9").contains("unknown subject `X9`; the model knows: F1, M1, F2"));
        assert!(err("7").contains("index 7 is out of range"));
        assert!(err("F1=0.5,M1=0.6").contains("sum to 1"));
        assert!(err("F1=1.5,M1=-0.5").contains("≥ 0"));
        assert!(err("F1=abc").contains("not a number"));
        assert!(Style::blend(vec![0.5, 0.5])
            .unwrap()
            .check_len(3)
            .unwrap_err()
            .to_string()
            .contains("2 weights"));
    }
}
