//! AUTO and the stored mission: starting it, MISSION_SET_CURRENT, an upload replacing it, and
//! the executor's goals and events.

use super::*;

impl Vehicle {
    /// A completed upload or a clear: stored (and saved); AUTO in flight holds where it is,
    /// as the mission it flew is gone.
    pub(super) fn mission_replaced(
        &mut self,
        mission: Mission,
        flight: &mut dyn FlightSystem,
        out: &mut Vec<Outgoing>,
    ) {
        let flying_auto = self.mode == FlightMode::Auto && self.executor.running();
        if let Err(why) = self.store_mission(mission) {
            out.extend(self.warning(&why.to_string()));
        }
        if flying_auto {
            self.enter_mode(FlightMode::Loiter, flight);
            out.extend(self.warning("mission replaced: holding in LOITER"));
        }
        out.push(broadcast(
            self.snapshot_message(flight, MISSION_CURRENT_DATA::ID),
        ));
    }

    /// MISSION_SET_CURRENT / DO_SET_MISSION_CURRENT.
    pub(super) fn set_current(
        &mut self,
        seq: u16,
        flight: &mut dyn FlightSystem,
    ) -> Result<(), SetCurrentError> {
        self.executor.set_current(&self.mission, seq)?;
        self.mission_finished = false;
        if self.mode == FlightMode::Auto && self.armed {
            self.run_executor(flight, &mut Vec::new());
        }
        Ok(())
    }

    /// Whether the stored mission has an item to fly after home.
    pub(super) fn has_mission(&self) -> bool {
        self.mission.len() > 1
    }

    /// Switches to AUTO and, when armed, starts the executor at `from_seq`.
    pub(super) fn start_mission(&mut self, from_seq: u16, flight: &mut dyn FlightSystem) {
        self.mode = FlightMode::Auto;
        self.yaw_slew = None;
        self.roi_ned_m = None;
        self.rtl = None;
        self.velocity_until_sim_s = None;
        self.mission_finished = false;
        if self.armed {
            self.executor.start(&self.mission, from_seq);
            self.run_executor(flight, &mut Vec::new());
        }
    }

    /// One executor update: its goal to the flight, its events as messages.
    pub(super) fn run_executor(&mut self, flight: &mut dyn FlightSystem, out: &mut Vec<Outgoing>) {
        let state = flight.state();
        let status = flight.status();
        // Turns are planned at the bank guidance flies them (a flight without the tunable:
        // guidance's default).
        let bank_max_deg = self
            .params
            .get(BANK_MAX_TUNABLE)
            .unwrap_or(GuidanceLimits::default().bank_max_deg);
        let (goal, events) = self.executor.update(
            &self.mission,
            &state,
            &status,
            &self.config.origin,
            self.cruise_speed_m_s,
            bank_max_deg,
        );
        if let Some(goal) = goal {
            self.set_goal(flight, goal);
        }
        for event in events {
            match event {
                ExecutorEvent::Reached(seq) => {
                    out.push(broadcast(MavMessage::MISSION_ITEM_REACHED(
                        MISSION_ITEM_REACHED_DATA { seq },
                    )));
                }
                ExecutorEvent::CurrentChanged(_) => {
                    out.push(broadcast(
                        self.snapshot_message(flight, MISSION_CURRENT_DATA::ID),
                    ));
                }
                ExecutorEvent::SetHome(position) => {
                    self.home = Home {
                        position,
                        pos_ned_m: self.config.origin.to_ned(&position),
                    };
                    out.push(broadcast(
                        self.snapshot_message(flight, HOME_POSITION_DATA::ID),
                    ));
                }
                ExecutorEvent::SpeedChanged(v) => {
                    self.cruise_speed_m_s = v.clamp(0.1, self.params.vehicle(names::SPEED_MAX));
                }
                ExecutorEvent::Finished => {
                    self.mission_finished = true;
                    out.extend(self.info("Mission complete"));
                }
                ExecutorEvent::LandedDisarm => {
                    self.disarm(flight);
                    out.extend(self.info("Landed: disarmed"));
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::mission_item;
    use crate::vehicle::test_support::*;

    /// The MISSION_ITEM_INT of an item at `ned` from the origin.
    fn item_at(
        seq: u16,
        command: MavCmd,
        frame: MavFrame,
        ned: Vector3<f64>,
        z: f32,
    ) -> MavMessage {
        let g = origin().to_geodetic(&ned);
        crate::testing::item_int(&mission_item(seq, command, frame, g.lat_deg, g.lon_deg, z))
    }

    /// Uploads `items` through the protocol; returns the final MISSION_ACK result.
    fn upload(v: &mut Vehicle, f: &mut PointMass, items: &[MavMessage]) -> MavMissionResult {
        let count = MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
            target_system: 1,
            target_component: 1,
            count: items.len() as u16,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
            opaque_id: 0,
        });
        let mut out = v.handle(0.0, GCS, &count, f);
        for _ in 0..=items.len() {
            let mut next = None;
            for o in &out {
                match &o.message {
                    MavMessage::MISSION_ACK(a) => return a.mavtype,
                    MavMessage::MISSION_REQUEST(r) => next = Some(r.seq),
                    MavMessage::MISSION_REQUEST_INT(r) => next = Some(r.seq),
                    _ => {}
                }
            }
            let seq = next.expect("a request or the ACK");
            out = v.handle(0.0, GCS, &items[seq as usize], f);
        }
        panic!("the upload did not end");
    }

    #[test]
    fn uploaded_mission_flies_in_auto_and_disarms_at_the_landing() {
        let dir = std::env::temp_dir().join(format!("vehicle-mission-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let mut f = PointMass::new();
        let mut v = vehicle(&f, Some(&dir));
        // AUTO without a mission is refused
        assert_eq!(
            set_mode(&mut v, &mut f, FlightMode::Auto),
            MavResult::MAV_RESULT_DENIED
        );
        let rel = MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT;
        let far = Vector3::new(60.0, 0.0, 0.0);
        let items = [
            item_at(
                0,
                MavCmd::MAV_CMD_NAV_WAYPOINT,
                MavFrame::MAV_FRAME_GLOBAL,
                Vector3::zeros(),
                150.0,
            ),
            item_at(1, MavCmd::MAV_CMD_NAV_TAKEOFF, rel, Vector3::zeros(), 10.0),
            item_at(2, MavCmd::MAV_CMD_NAV_WAYPOINT, rel, far, 10.0),
            item_at(3, MavCmd::MAV_CMD_NAV_LAND, rel, far, 0.0),
        ];
        assert_eq!(
            upload(&mut v, &mut f, &items),
            MavMissionResult::MAV_MISSION_ACCEPTED
        );
        assert_eq!(v.mission().len(), 4);
        assert!(
            crate::store::load(&dir).unwrap().is_some(),
            "the mission is saved"
        );
        assert_eq!(
            set_mode(&mut v, &mut f, FlightMode::Guided),
            MavResult::MAV_RESULT_ACCEPTED
        );
        assert_eq!(arm(&mut v, &mut f), MavResult::MAV_RESULT_ACCEPTED);
        assert_eq!(
            set_mode(&mut v, &mut f, FlightMode::Auto),
            MavResult::MAV_RESULT_ACCEPTED
        );
        let mut reached = Vec::new();
        for _ in 0..6000 {
            f.step();
            for o in v.after_step(&mut f) {
                if let MavMessage::MISSION_ITEM_REACHED(r) = o.message {
                    reached.push(r.seq);
                }
            }
            if !v.armed() {
                break;
            }
        }
        assert!(!v.armed(), "landed and disarmed; goal {:?}", f.goal);
        assert_eq!(reached, vec![1, 2, 3]);
        assert!(
            (f.pos_ned_m - far).norm() < 2.5, // the last waypoint's 2 m acceptance radius
            "landed at {:?}",
            f.pos_ned_m
        );
        // a rejected upload keeps the stored mission
        let mut bad = items.clone();
        bad[2] = item_at(
            2,
            MavCmd::MAV_CMD_DO_SET_SERVO,
            MavFrame::MAV_FRAME_MISSION,
            Vector3::zeros(),
            0.0,
        );
        assert_ne!(
            upload(&mut v, &mut f, &bad),
            MavMissionResult::MAV_MISSION_ACCEPTED
        );
        assert_eq!(v.mission().len(), 4);
        assert_eq!(
            v.mission().get(2).unwrap().command,
            MavCmd::MAV_CMD_NAV_WAYPOINT
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
