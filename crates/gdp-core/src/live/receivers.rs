//! The live receivers a stream's frames go to as they come ([`super::vmc`], [`super::live_link`]),
//! and how many frames each could not be sent: a live stream goes on without them.

use super::live_link::LiveLinkSender;
use super::vmc::{VmcNames, VmcSender};
use crate::error::{GdpError, Result};
use crate::rig::arkit::in_arkit_spelling;
use crate::stream::StreamFrame;

/// Where frames go, and what to call them there.
#[derive(Debug, Clone, Default)]
pub struct LiveReceiverSpec {
    /// A VMC receiver's `host[:port]`, and how it names the blendshapes.
    pub vmc: Option<(String, VmcNames)>,
    /// Unreal's Live Link `host[:port]`, and the subject name.
    pub live_link: Option<(String, String)>,
}

enum Sender {
    Vmc(VmcSender),
    LiveLink(LiveLinkSender),
}

struct Receiver {
    /// "VMC receiver 127.0.0.1:39539", "Live Link 127.0.0.1:11111".
    name: String,
    sender: Sender,
    failed: usize,
}

/// The receivers of one stream.
pub struct LiveReceivers {
    receivers: Vec<Receiver>,
}

impl LiveReceivers {
    /// The receivers `spec` names, for a stream's weights named `weight_names` (the rig's, in any
    /// common ARKit spelling: they are sent in ARKit's) at `fps`.
    pub fn new(spec: &LiveReceiverSpec, weight_names: &[String], fps: f64) -> Result<Self> {
        if (spec.vmc.is_some() || spec.live_link.is_some()) && weight_names.is_empty() {
            return Err(GdpError::Setting(
                "live receivers get the face rig's weights, and this stream has none (no rig whose neutral is the template)".into(),
            ));
        }
        let names = in_arkit_spelling(weight_names);
        let mut receivers = Vec::new();
        if let Some((target, spelling)) = &spec.vmc {
            let sender = VmcSender::new(target, &names, *spelling)?;
            receivers.push(Receiver {
                name: format!("VMC receiver {}", sender.target()),
                sender: Sender::Vmc(sender),
                failed: 0,
            });
        }
        if let Some((target, subject)) = &spec.live_link {
            let sender = LiveLinkSender::new(target, subject, &names, fps.round() as i32)?;
            receivers.push(Receiver {
                name: format!("Live Link {} (subject {subject:?})", sender.target()),
                sender: Sender::LiveLink(sender),
                failed: 0,
            });
        }
        Ok(Self { receivers })
    }

    /// Each receiver's name, as the errors and [`LiveReceivers::failures`] give it.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.receivers.iter().map(|r| r.name.as_str())
    }

    /// Sends `frame` to every receiver. Returns the error of each receiver that failed for the first
    /// time (later failures are only counted), for the caller to report once.
    pub fn send(&mut self, frame: &StreamFrame) -> Vec<GdpError> {
        let mut first_failures = Vec::new();
        for r in &mut self.receivers {
            let sent = match &r.sender {
                Sender::Vmc(s) => s.send(frame.time_secs, &frame.weights, frame.motion.as_ref()),
                Sender::LiveLink(s) => s.send(frame.index, &frame.weights, frame.motion.as_ref()),
            };
            if let Err(e) = sent {
                if r.failed == 0 {
                    first_failures.push(e);
                }
                r.failed += 1;
            }
        }
        first_failures
    }

    /// (receiver, frames not sent) for each receiver that missed any.
    pub fn failures(&self) -> impl Iterator<Item = (&str, usize)> {
        self.receivers
            .iter()
            .filter(|r| r.failed > 0)
            .map(|r| (r.name.as_str(), r.failed))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn receivers_need_weights_and_name_where_they_send() {
        let spec = LiveReceiverSpec {
            vmc: Some(("127.0.0.1".into(), VmcNames::Arkit)),
            live_link: Some(("127.0.0.1:11112".into(), "Face".into())),
        };
        let e = LiveReceivers::new(&spec, &[], 60.0)
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("this stream has none"), "{e}");
        let r = LiveReceivers::new(&spec, &["JawOpen".into()], 60.0).unwrap();
        let names: Vec<&str> = r.names().collect();
        assert_eq!(
            names,
            [
                "VMC receiver 127.0.0.1:39539",
                "Live Link 127.0.0.1:11112 (subject \"Face\")"
            ]
        );
        let none = LiveReceivers::new(&LiveReceiverSpec::default(), &[], 60.0).unwrap();
        assert_eq!(none.names().count(), 0);
    }
}
