//! The per-message stream scheduler: which message goes out when, at the default rates of
//! [`DEFAULT_RATES_HZ`], changed by SET_MESSAGE_INTERVAL and REQUEST_DATA_STREAM (ArduPilot's
//! stream groups). Intervals are shared by all peers; the messages themselves are built by
//! [`crate::telemetry`].
//!
//! Streams are paced on the **simulation clock**, as ArduPilot's SITL schedules them: a rate is
//! per second of simulation time, so that at a speed-up of 30 a ground station gets 30 times
//! the messages per wall second, each one simulated interval apart.

use crate::dialect::*;
use mavlink::MessageData;

/// One streamed message and its schedule on the simulation clock.
#[derive(Debug, Clone)]
struct Stream {
    id: u32,
    default_interval_s: Option<f64>,
    interval_s: Option<f64>,
    next_due_s: f64,
}

/// Why an interval was not changed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IntervalError {
    #[error("message {0} is not streamed by this vehicle")]
    NotStreamed(u32),
    #[error("interval {0} µs is outside 1000..=100000000 (or −1 to stop, 0 for the default)")]
    OutOfRange(f32),
}

/// Default streams: (message id, default rate in Hz; 0 = on request only).
pub const DEFAULT_RATES_HZ: [(u32, f64); 19] = [
    (HEARTBEAT_DATA::ID, 1.0),
    (SYS_STATUS_DATA::ID, 2.0),
    (SYSTEM_TIME_DATA::ID, 1.0),
    (ATTITUDE_DATA::ID, 10.0),
    (ATTITUDE_QUATERNION_DATA::ID, 10.0),
    (LOCAL_POSITION_NED_DATA::ID, 10.0),
    (GLOBAL_POSITION_INT_DATA::ID, 10.0),
    (GPS_RAW_INT_DATA::ID, 5.0),
    (VFR_HUD_DATA::ID, 4.0),
    (EXTENDED_SYS_STATE_DATA::ID, 1.0),
    (HOME_POSITION_DATA::ID, 1.0),
    (MISSION_CURRENT_DATA::ID, 1.0),
    (NAV_CONTROLLER_OUTPUT_DATA::ID, 2.0),
    (SERVO_OUTPUT_RAW_DATA::ID, 2.0),
    (RC_CHANNELS_DATA::ID, 2.0),
    (NAMED_VALUE_FLOAT_DATA::ID, 2.0),
    (EKF_STATUS_REPORT_DATA::ID, 2.0),
    (AHRS_DATA::ID, 2.0),
    (VIBRATION_DATA::ID, 1.0),
];

/// The per-message interval scheduler.
#[derive(Debug, Clone)]
pub struct Scheduler {
    streams: Vec<Stream>,
}

impl Default for Scheduler {
    fn default() -> Self {
        Self::new()
    }
}

impl Scheduler {
    /// Every stream at its default rate, all due at time 0.
    pub fn new() -> Self {
        Self {
            streams: DEFAULT_RATES_HZ
                .iter()
                .map(|&(id, hz)| {
                    let interval = (hz > 0.0).then(|| 1.0 / hz);
                    Stream {
                        id,
                        default_interval_s: interval,
                        interval_s: interval,
                        next_due_s: 0.0,
                    }
                })
                .collect(),
        }
    }

    fn stream_mut(&mut self, id: u32) -> Option<&mut Stream> {
        self.streams.iter_mut().find(|s| s.id == id)
    }

    /// Whether the vehicle streams message `id`.
    pub fn streams(&self, id: u32) -> bool {
        self.streams.iter().any(|s| s.id == id)
    }

    /// The current interval of a stream (s); `None` when stopped or not streamed.
    pub fn interval_s(&self, id: u32) -> Option<f64> {
        self.streams
            .iter()
            .find(|s| s.id == id)
            .and_then(|s| s.interval_s)
    }

    /// SET_MESSAGE_INTERVAL semantics: −1 stops the stream, 0 restores its default, a
    /// positive value is the interval in µs (1 ms to 100 s). The next message is due now.
    pub fn set_interval_us(
        &mut self,
        id: u32,
        interval_us: f32,
        now_s: f64,
    ) -> Result<(), IntervalError> {
        let stream = self.stream_mut(id).ok_or(IntervalError::NotStreamed(id))?;
        stream.interval_s = if interval_us == -1.0 {
            None
        } else if interval_us == 0.0 {
            stream.default_interval_s
        } else if (1000.0..=1e8).contains(&interval_us) {
            Some(f64::from(interval_us) * 1e-6)
        } else {
            return Err(IntervalError::OutOfRange(interval_us));
        };
        stream.next_due_s = now_s;
        Ok(())
    }

    /// REQUEST_DATA_STREAM: a legacy stream group at `rate_hz` (0 or `start` false stops it).
    /// Groups as ArduPilot's (of the messages sent here): 0 all, 1 raw sensors (none here), 2
    /// extended status (SYS_STATUS, MISSION_CURRENT, GPS_RAW_INT, NAV_CONTROLLER_OUTPUT), 3 RC
    /// channels (SERVO_OUTPUT_RAW, RC_CHANNELS), 6 position (GLOBAL_POSITION_INT,
    /// LOCAL_POSITION_NED), 10 extra 1 (ATTITUDE, ATTITUDE_QUATERNION), 11 extra 2 (VFR_HUD),
    /// 12 extra 3 (AHRS, SYSTEM_TIME, EKF_STATUS_REPORT, VIBRATION, EXTENDED_SYS_STATE,
    /// NAMED_VALUE_FLOAT). HEARTBEAT and HOME_POSITION are in no group. Returns whether the
    /// group is known.
    pub fn request_data_stream(
        &mut self,
        group: u8,
        rate_hz: u16,
        start: bool,
        now_s: f64,
    ) -> bool {
        let ids: Vec<u32> = match group {
            0 => self
                .streams
                .iter()
                .map(|s| s.id)
                .filter(|&id| id != HEARTBEAT_DATA::ID && id != HOME_POSITION_DATA::ID)
                .collect(),
            1 => Vec::new(),
            2 => vec![
                SYS_STATUS_DATA::ID,
                MISSION_CURRENT_DATA::ID,
                GPS_RAW_INT_DATA::ID,
                NAV_CONTROLLER_OUTPUT_DATA::ID,
            ],
            3 => vec![SERVO_OUTPUT_RAW_DATA::ID, RC_CHANNELS_DATA::ID],
            6 => vec![GLOBAL_POSITION_INT_DATA::ID, LOCAL_POSITION_NED_DATA::ID],
            10 => vec![ATTITUDE_DATA::ID, ATTITUDE_QUATERNION_DATA::ID],
            11 => vec![VFR_HUD_DATA::ID],
            12 => vec![
                AHRS_DATA::ID,
                SYSTEM_TIME_DATA::ID,
                EKF_STATUS_REPORT_DATA::ID,
                VIBRATION_DATA::ID,
                EXTENDED_SYS_STATE_DATA::ID,
                NAMED_VALUE_FLOAT_DATA::ID,
            ],
            _ => return false,
        };
        let interval = (start && rate_hz > 0).then(|| 1.0 / f64::from(rate_hz));
        for id in ids {
            if let Some(s) = self.stream_mut(id) {
                s.interval_s = interval;
                s.next_due_s = now_s;
            }
        }
        true
    }

    /// The streams due at simulation time `now_s`, each rescheduled one interval on (or one interval
    /// from now when the polls fell behind by more than an interval).
    pub fn due(&mut self, now_s: f64) -> Vec<u32> {
        let mut ids = Vec::new();
        for s in &mut self.streams {
            let Some(interval) = s.interval_s else {
                continue;
            };
            if s.next_due_s <= now_s {
                ids.push(s.id);
                s.next_due_s += interval;
                if s.next_due_s <= now_s {
                    s.next_due_s = now_s + interval;
                }
            }
        }
        ids
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scheduler_follows_the_rates_and_interval_changes() {
        let mut s = Scheduler::new();
        let count = |s: &mut Scheduler, id: u32, from: f64, to: f64| {
            let mut n = 0;
            let mut t = from;
            while t < to - 1e-9 {
                n += s.due(t).iter().filter(|&&i| i == id).count();
                t += 0.001;
            }
            n
        };
        // defaults over 2 s: 10 Hz attitude, 1 Hz heartbeat
        assert_eq!(count(&mut s, ATTITUDE_DATA::ID, 0.0, 2.0), 20);
        let mut s2 = Scheduler::new();
        assert_eq!(count(&mut s2, HEARTBEAT_DATA::ID, 0.0, 2.0), 2);
        // 50 Hz from t = 2 s
        s.set_interval_us(ATTITUDE_DATA::ID, 20_000.0, 2.0).unwrap();
        assert_eq!(count(&mut s, ATTITUDE_DATA::ID, 2.0, 3.0), 50);
        // stop, then default again
        s.set_interval_us(ATTITUDE_DATA::ID, -1.0, 3.0).unwrap();
        assert_eq!(count(&mut s, ATTITUDE_DATA::ID, 3.0, 4.0), 0);
        s.set_interval_us(ATTITUDE_DATA::ID, 0.0, 4.0).unwrap();
        assert_eq!(count(&mut s, ATTITUDE_DATA::ID, 4.0, 5.0), 10);
        assert_eq!(
            s.set_interval_us(ATTITUDE_DATA::ID, 10.0, 5.0),
            Err(IntervalError::OutOfRange(10.0))
        );
        assert_eq!(
            s.set_interval_us(BATTERY_STATUS_DATA::ID, 1e5, 5.0),
            Err(IntervalError::NotStreamed(BATTERY_STATUS_DATA::ID))
        );
        // HOME_POSITION streams at 1 Hz
        assert_eq!(s.interval_s(HOME_POSITION_DATA::ID), Some(1.0));
    }

    #[test]
    fn data_stream_groups_set_their_messages() {
        let mut s = Scheduler::new();
        assert!(s.request_data_stream(6, 4, true, 0.0));
        assert_eq!(s.interval_s(GLOBAL_POSITION_INT_DATA::ID), Some(0.25));
        assert_eq!(s.interval_s(LOCAL_POSITION_NED_DATA::ID), Some(0.25));
        assert_eq!(s.interval_s(ATTITUDE_DATA::ID), Some(0.1));
        assert!(s.request_data_stream(0, 0, false, 0.0));
        assert_eq!(s.interval_s(ATTITUDE_DATA::ID), None);
        assert_eq!(s.interval_s(HEARTBEAT_DATA::ID), Some(1.0));
        assert!(!s.request_data_stream(99, 4, true, 0.0));
    }
}
