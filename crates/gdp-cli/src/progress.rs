//! A spinner on stderr while long work runs, when stderr is a terminal (nothing when piped).

use std::io::IsTerminal;
use std::time::Duration;

/// Shows `message` with a ticking spinner and the time elapsed until [`Spinner::finish`] (or drop).
pub struct Spinner(Option<indicatif::ProgressBar>);

impl Spinner {
    pub fn start(message: String) -> Self {
        Self(std::io::stderr().is_terminal().then(|| {
            let bar = indicatif::ProgressBar::new_spinner();
            bar.set_style(
                indicatif::ProgressStyle::with_template("{spinner} {msg} ({elapsed})")
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_spinner()),
            );
            bar.set_message(message);
            bar.enable_steady_tick(Duration::from_millis(120));
            bar
        }))
    }

    pub fn set_message(&self, message: String) {
        if let Some(bar) = &self.0 {
            bar.set_message(message);
        }
    }

    pub fn finish(self) {}
}

impl Drop for Spinner {
    fn drop(&mut self) {
        if let Some(bar) = &self.0 {
            bar.finish_and_clear();
        }
    }
}
