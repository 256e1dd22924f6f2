//! STATUSTEXTs: chunked when long, the same warning at most once per [`REPEAT_TEXT_S`].

use super::*;

/// Simulation time (s) within which a STATUSTEXT of the same text is not sent again.
pub const REPEAT_TEXT_S: f64 = 5.0;
/// Distinct texts remembered for the repeat limit.
pub(super) const MAX_RECENT_TEXTS: usize = 64;

impl Vehicle {
    /// A WARNING (refusals), rate-limited: nothing when the same text went out less than
    /// [`REPEAT_TEXT_S`] ago (the next one sent says how many were held back).
    pub(super) fn warning(&self, text: &str) -> Vec<Outgoing> {
        let now = self.now_sim_s.get();
        let mut recent = self.recent_texts.borrow_mut();
        recent.retain(|(_, sent, held)| now - sent < REPEAT_TEXT_S || *held > 0);
        let held_back = match recent.iter_mut().find(|(t, ..)| t == text) {
            Some((_, sent, held)) if now - *sent < REPEAT_TEXT_S => {
                *held += 1;
                return Vec::new();
            }
            Some((_, sent, held)) => {
                *sent = now;
                std::mem::take(held)
            }
            None => {
                if recent.len() >= MAX_RECENT_TEXTS {
                    recent.remove(0);
                }
                recent.push((text.to_string(), now, 0));
                0
            }
        };
        drop(recent);
        let full = if held_back > 0 {
            format!("{text} ({held_back} more)")
        } else {
            text.to_string()
        };
        self.text(MavSeverity::MAV_SEVERITY_WARNING, &full)
    }

    pub(super) fn info(&self, text: &str) -> Vec<Outgoing> {
        self.text(MavSeverity::MAV_SEVERITY_INFO, text)
    }

    /// A STATUSTEXT to every peer, in chunks when longer than 50 bytes.
    pub(super) fn text(&self, severity: MavSeverity, text: &str) -> Vec<Outgoing> {
        self.text_id.set(self.text_id.get().wrapping_add(1).max(1));
        telemetry::statustexts(severity, text, self.text_id.get())
            .into_iter()
            .map(broadcast)
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vehicle::test_support::*;

    #[test]
    fn repeated_texts_are_limited_and_long_ones_chunked() {
        let (mut v, mut f) = airborne();
        assert_eq!(
            set_mode(&mut v, &mut f, FlightMode::Loiter),
            MavResult::MAV_RESULT_ACCEPTED
        );
        let sp = velocity_setpoint([1.0, 0.0, 0.0], 0b110111000111);
        let mut said = 0;
        let t0 = f.time_s;
        for i in 0..100 {
            // 20 Hz for 5 s of simulation time (the flight's clock moved, not stepped; the
            // link time is another clock)
            f.time_s = t0 + f64::from(i) * 0.05;
            let out = v.handle(0.0, GCS, &sp, &mut f);
            said += texts(&out).len();
        }
        assert_eq!(said, 1);
        f.time_s = t0 + 5.01;
        let out = v.handle(0.0, GCS, &sp, &mut f);
        assert_eq!(
            texts(&out),
            vec!["setpoint ignored in LOITER (99 more)".to_string()]
        );
        // a text longer than 50 bytes goes in chunks with one id
        f.time_s = t0 + 20.0;
        let out = command(&mut v, &mut f, MavCmd::MAV_CMD_DO_SET_SERVO, &[9.0, 1500.0]);
        let chunks: Vec<_> = out
            .iter()
            .filter_map(|o| match &o.message {
                MavMessage::STATUSTEXT(s) => {
                    Some((s.id, s.chunk_seq, s.text.to_str().unwrap_or("").to_string()))
                }
                _ => None,
            })
            .collect();
        assert!(chunks.len() >= 2, "{chunks:?}");
        assert!(chunks.iter().all(|c| c.0 == chunks[0].0 && c.0 != 0));
        assert_eq!(
            chunks.iter().map(|c| c.1).collect::<Vec<_>>(),
            (0..chunks.len() as u8).collect::<Vec<_>>()
        );
        let whole: String = chunks.iter().map(|c| c.2.as_str()).collect();
        assert!(
            whole.starts_with("DO_SET_SERVO: refused") && whole.ends_with("no others"),
            "{whole}"
        );
    }
}
