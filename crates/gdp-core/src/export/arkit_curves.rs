//! Solved rig weights as the 52 ARKit curves, and their two text formats: Live Link Face's CSV and a
//! JSON of named curves.

use std::io::Write;
use std::path::Path;

use ndarray::Array2;

use crate::atomic::write_atomically;
use crate::error::Result;
use crate::motion::MotionFrame;
use crate::rig::arkit::{arkit_name, pascal_case, ARKIT_NAMES};
use crate::rig::SolvedWeights;

/// Live Link Face's columns after the 52 blendshapes: the motion layer's head and eye angles
/// (radians), 0 without it.
pub const HEAD_AND_EYES: [&str; 9] = [
    "HeadYaw",
    "HeadPitch",
    "HeadRoll",
    "LeftEyeYaw",
    "LeftEyePitch",
    "LeftEyeRoll",
    "RightEyeYaw",
    "RightEyePitch",
    "RightEyeRoll",
];

/// `[T, 52]` ARKit weights in [`ARKIT_NAMES`] order; shapes the rig lacks are 0. `angles` `[T, 9]`:
/// [`HEAD_AND_EYES`], 0 without the motion layer.
#[derive(Debug, Clone, PartialEq)]
pub struct ArkitCurves {
    pub fps: f32,
    pub values: Array2<f32>,
    pub angles: Array2<f32>,
}

impl ArkitCurves {
    /// Each rig target whose name is an ARKit name (in any common spelling) fills that column.
    pub fn from_solved(solved: &SolvedWeights) -> Self {
        let mut values = Array2::zeros((solved.weights.nrows(), ARKIT_NAMES.len()));
        for (k, name) in solved.names.iter().enumerate() {
            if let Some(column) =
                arkit_name(name).and_then(|a| ARKIT_NAMES.iter().position(|n| *n == a))
            {
                values.column_mut(column).assign(&solved.weights.column(k));
            }
        }
        Self {
            fps: solved.fps,
            angles: Array2::zeros((values.nrows(), HEAD_AND_EYES.len())),
            values,
        }
    }

    /// The motion layer's curves (eyes, brows) in their columns, and its head and eye angles; a
    /// frame per row (rows past `motion`'s end keep what they had).
    pub fn with_motion(mut self, motion: &[MotionFrame]) -> Self {
        for (t, m) in motion.iter().enumerate().take(self.values.nrows()) {
            for (name, v) in crate::motion::arkit::curves(m) {
                if let Some(k) = ARKIT_NAMES.iter().position(|n| *n == name) {
                    self.values[[t, k]] = v;
                }
            }
            for (k, a) in crate::motion::arkit::head_and_eye_angles(m)
                .into_iter()
                .enumerate()
            {
                self.angles[[t, k]] = a;
            }
        }
        self
    }

    /// `Timecode,BlendShapeCount,EyeBlinkLeft,…,TongueOut,HeadYaw,…,RightEyeRoll`, a row per frame, as
    /// Live Link Face records. The timecode is `HH:MM:SS:FF.mmm` from 0, `FF` the frame in its second.
    pub fn write_live_link_csv(&self, path: &Path) -> Result<()> {
        write_atomically(path, |w| {
            let names: Vec<String> = ARKIT_NAMES
                .iter()
                .map(|n| pascal_case(n))
                .chain(HEAD_AND_EYES.iter().map(|s| s.to_string()))
                .collect();
            writeln!(w, "Timecode,BlendShapeCount,{}", names.join(","))?;
            let per_second = self.fps.round().max(1.0) as usize;
            for (i, (row, angles)) in self
                .values
                .outer_iter()
                .zip(self.angles.outer_iter())
                .enumerate()
            {
                let (seconds, frame) = (i / per_second, i % per_second);
                let timecode = format!(
                    "{:02}:{:02}:{:02}:{:02}.000",
                    seconds / 3600,
                    seconds / 60 % 60,
                    seconds % 60,
                    frame
                );
                let values: Vec<String> = row
                    .iter()
                    .map(|v| format!("{v:.6}"))
                    .chain(angles.iter().map(|v| format!("{v:.6}")))
                    .collect();
                writeln!(w, "{timecode},{},{}", names.len(), values.join(","))?;
            }
            Ok(())
        })
    }

    /// `{"fps": 60, "frames": T, "curves": {"eyeBlinkLeft": [T values], …}, "angles": {"HeadYaw":
    /// [T radians], …}}`: all 52 ARKit names, and Live Link Face's nine head and eye angles.
    pub fn write_json(&self, path: &Path) -> Result<()> {
        let curves: serde_json::Map<String, serde_json::Value> = ARKIT_NAMES
            .iter()
            .enumerate()
            .map(|(k, n)| (n.to_string(), self.values.column(k).to_vec().into()))
            .collect();
        let angles: serde_json::Map<String, serde_json::Value> = HEAD_AND_EYES
            .iter()
            .enumerate()
            .map(|(k, n)| (n.to_string(), self.angles.column(k).to_vec().into()))
            .collect();
        let doc = serde_json::json!({"fps": self.fps, "frames": self.values.nrows(), "curves": curves, "angles": angles});
        write_atomically(path, |w| {
            serde_json::to_writer(&mut *w, &doc).map_err(std::io::Error::other)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_has_live_link_columns_and_ict_names_land_in_arkit_columns() {
        let solved = SolvedWeights {
            names: vec!["jawOpen".into(), "mouthPress_L".into(), "notAShape".into()],
            weights: ndarray::arr2(&[[0.5, 0.25, 1.0], [0.0, 1.0, 1.0]]),
            fps: 60.0,
            residual_rms: 0.0,
            residual_max: 0.0,
        };
        let curves = ArkitCurves::from_solved(&solved);
        let jaw = ARKIT_NAMES.iter().position(|n| *n == "jawOpen").unwrap();
        let press = ARKIT_NAMES
            .iter()
            .position(|n| *n == "mouthPressLeft")
            .unwrap();
        assert_eq!(curves.values[[0, jaw]], 0.5);
        assert_eq!(curves.values[[1, press]], 1.0);
        assert_eq!(curves.values.sum(), 0.5 + 0.25 + 1.0);
        let dir = crate::testing::Scratch::new("curves");
        curves.write_live_link_csv(&dir.join("a.csv")).unwrap();
        let text = std::fs::read_to_string(dir.join("a.csv")).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert!(
            lines[0].starts_with("Timecode,BlendShapeCount,EyeBlinkLeft,EyeLookDownLeft,"),
            "{}",
            lines[0]
        );
        assert!(lines[0].ends_with(",TongueOut,HeadYaw,HeadPitch,HeadRoll,LeftEyeYaw,LeftEyePitch,LeftEyeRoll,RightEyeYaw,RightEyePitch,RightEyeRoll"));
        assert_eq!(lines[0].split(',').count(), 2 + 61);
        assert!(lines[2].starts_with("00:00:00:01.000,61,"), "{}", lines[2]);
        let jaw_col = lines[0].split(',').position(|c| c == "JawOpen").unwrap();
        assert_eq!(lines[1].split(',').nth(jaw_col), Some("0.500000"));
        curves.write_json(&dir.join("a.json")).unwrap();
        let doc: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.join("a.json")).unwrap()).unwrap();
        assert_eq!(doc["curves"]["jawOpen"][0], 0.5);
        assert_eq!(doc["curves"].as_object().unwrap().len(), 52);
    }
}
