//! The SITL loop: the flight advanced in lockstep, one fixed period per step, with the
//! vehicle protocol between steps and wall-clock pacing by the speed-up.
//!
//! Received messages are applied between steps (while the loop waits for the next step's wall
//! time, or before the next step when it runs behind), so the flight only ever sees inputs at
//! step boundaries. Wall time sets the pace only: step `k` is due at wall time
//! `t0 + k·period / speedup` (re-anchored when SIM_SPEEDUP changes, and when the flight is
//! more than [`MAX_LAG`] behind, so that a slow stretch is not caught up in a burst); the
//! physics never reads it. The loop ends when `stop` completes (Ctrl-C, SIGTERM), after the
//! links have flushed the tlog and saved the signing state.

use crate::endpoint::{Datagram, LinkStats, Links};
use crate::flight::FlightSystem;
use crate::vehicle::Vehicle;
use std::future::Future;
use std::io;
use std::time::{Duration, Instant};

/// Largest lag behind the wall-clock schedule that is caught up (s of wall time).
pub const MAX_LAG: Duration = Duration::from_millis(200);
/// Polling between steps (the mission transfer's link-time retries) at least this often;
/// telemetry is due in simulation time, so it only comes due after a step.
const POLL: Duration = Duration::from_millis(5);
/// Peer expiry and tlog flushing this often.
const HOUSEKEEPING: Duration = Duration::from_secs(1);

/// What a run did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunSummary {
    /// Simulation time at the end (s).
    pub sim_time_s: f64,
    /// Steps taken.
    pub steps: u64,
    /// Wall time of the run (s).
    pub wall_time_s: f64,
    pub links: LinkStats,
}

/// Completes on Ctrl-C or SIGTERM.
pub async fn shutdown_signal() {
    #[cfg(unix)]
    {
        use tokio::signal::unix::{SignalKind, signal};
        match signal(SignalKind::terminate()) {
            Ok(mut term) => {
                tokio::select! {
                    _ = tokio::signal::ctrl_c() => {}
                    _ = term.recv() => {}
                }
            }
            Err(_) => {
                let _ = tokio::signal::ctrl_c().await;
            }
        }
    }
    #[cfg(not(unix))]
    {
        let _ = tokio::signal::ctrl_c().await;
    }
}

/// Runs the vehicle until `stop` completes.
pub async fn run(
    flight: &mut dyn FlightSystem,
    vehicle: &mut Vehicle,
    links: &mut Links,
    stop: impl Future<Output = ()>,
) -> io::Result<RunSummary> {
    let start = Instant::now();
    let link_s = |at: Instant| at.duration_since(start).as_secs_f64();
    let startup = vehicle.start(flight);
    links.send(&startup);
    let period = flight.period_s();
    let mut speedup = vehicle.speedup();
    let mut anchor = start;
    let mut steps_since_anchor: u64 = 0;
    let mut steps: u64 = 0;
    let mut last_poll = start;
    let mut last_housekeeping = start;
    tokio::pin!(stop);
    loop {
        let due =
            anchor + Duration::from_secs_f64((steps_since_anchor + 1) as f64 * period / speedup);
        // Between steps: messages as they come, link-time polling, until the step is due.
        loop {
            let wake = due.min(last_poll + POLL);
            tokio::select! {
                biased;
                () = &mut stop => {
                    links.finish(Instant::now())?;
                    return Ok(RunSummary {
                        sim_time_s: flight.state().time_s,
                        steps,
                        wall_time_s: link_s(Instant::now()),
                        links: links.stats(),
                    });
                }
                d = links.recv() => match d {
                    Some(d) => deliver(&d, flight, vehicle, links, link_s(d.at)),
                    None => return Err(io::Error::other("every socket closed")),
                },
                () = tokio::time::sleep_until(wake.into()) => {
                    let now = Instant::now();
                    if now >= last_poll + POLL {
                        last_poll = now;
                        let out = vehicle.poll(link_s(now), flight);
                        links.send(&out);
                    }
                    if now >= due {
                        break;
                    }
                }
            }
        }
        // Let the runtime poll its sockets and signals once per step, also when the loop runs
        // behind (the waits above then complete at once and never park the runtime).
        tokio::task::yield_now().await;
        flight.step();
        steps += 1;
        steps_since_anchor += 1;
        let out = vehicle.after_step(flight);
        links.send(&out);
        let now = Instant::now();
        last_poll = now;
        let out = vehicle.poll(link_s(now), flight);
        links.send(&out);
        if now >= last_housekeeping + HOUSEKEEPING {
            last_housekeeping = now;
            links.housekeeping(now)?;
        }
        let new_speedup = vehicle.speedup();
        let behind = now.saturating_duration_since(
            anchor + Duration::from_secs_f64(steps_since_anchor as f64 * period / speedup),
        );
        if new_speedup != speedup || behind > MAX_LAG {
            speedup = new_speedup;
            anchor = now;
            steps_since_anchor = 0;
        }
    }
}

/// Decodes one datagram and hands its messages to the vehicle.
fn deliver(
    d: &Datagram,
    flight: &mut dyn FlightSystem,
    vehicle: &mut Vehicle,
    links: &mut Links,
    link_s: f64,
) {
    for (from, msg) in links.decode(d) {
        let out = vehicle.handle(link_s, from, &msg, flight);
        links.send(&out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dialect::*;
    use crate::endpoint::EndpointSpec;
    use crate::geo::Geodetic;
    use crate::params::{Params, names};
    use crate::testing::PointMass;
    use crate::vehicle::COMPONENT_ID;
    use mavlink::MavlinkReader;
    use tokio::net::UdpSocket;

    /// A vehicle (system 1, origin at 0°, 0°, in memory) flying `flight` at `speedup`.
    fn vehicle_at_speedup(flight: &mut PointMass, speedup: f64) -> Vehicle {
        let mut params = Params::new(flight.tunables(), None);
        params
            .set_transient(names::SIM_SPEEDUP, speedup, flight)
            .unwrap();
        let origin = Geodetic {
            lat_deg: 0.0,
            lon_deg: 0.0,
            alt_m: 0.0,
        };
        Vehicle::new(crate::testing::vehicle_config(origin, 0), params)
    }

    #[tokio::test]
    async fn lockstep_paced_by_the_speedup_and_answers_between_steps() {
        let mut flight = PointMass::new();
        let mut vehicle = vehicle_at_speedup(&mut flight, 50.0);
        let gcs = UdpSocket::bind("127.0.0.1:0").await.unwrap();
        let gcs_addr = gcs.local_addr().unwrap();
        let mut links = Links::open(&[EndpointSpec::Out(gcs_addr)], 1, COMPONENT_ID, None)
            .await
            .unwrap();
        let client = async {
            // the first heartbeat tells us where the vehicle is
            let mut buf = [0u8; 2048];
            let vehicle_addr = loop {
                let (n, from) = gcs.recv_from(&mut buf).await.unwrap();
                let mut r = MavlinkReader::new(&buf[..n]);
                if let Ok((_, MavMessage::HEARTBEAT(_))) = r.read_any_message::<MavMessage>() {
                    break from;
                }
            };
            let cmd = MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
                target_system: 1,
                target_component: 1,
                command: MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
                param1: 1.0,
                ..COMMAND_LONG_DATA::DEFAULT
            });
            let mut frame = Vec::new();
            let header = crate::testing::gcs_header(0);
            mavlink::write_v2_msg(&mut frame, header, &cmd).unwrap();
            let sent = Instant::now();
            gcs.send_to(&frame, vehicle_addr).await.unwrap();
            let ack = loop {
                let (n, _) = gcs.recv_from(&mut buf).await.unwrap();
                let mut r = MavlinkReader::new(&buf[..n]);
                if let Ok((_, MavMessage::COMMAND_ACK(a))) = r.read_any_message::<MavMessage>() {
                    break a;
                }
            };
            let latency = sent.elapsed();
            tokio::time::sleep(Duration::from_millis(400)).await;
            (ack, latency)
        };
        let (summary, (ack, latency)) = tokio::join!(
            run(&mut flight, &mut vehicle, &mut links, async {
                tokio::time::sleep(Duration::from_millis(600)).await
            }),
            client
        );
        let summary = summary.unwrap();
        assert_eq!(ack.result, MavResult::MAV_RESULT_ACCEPTED);
        assert!(vehicle.armed());
        assert!(latency < Duration::from_millis(50), "ACK after {latency:?}");
        // 0.6 s of wall time at 50× is 30 s of simulation, 3000 steps of 10 ms
        assert!(
            (summary.sim_time_s - 30.0).abs() < 3.0,
            "simulated {} s in {} s",
            summary.sim_time_s,
            summary.wall_time_s
        );
        assert!((summary.steps as f64 * 0.01 - summary.sim_time_s).abs() < 1e-6);
    }

    /// Flat out (far behind the wall-clock schedule) the loop still services its sockets and
    /// signals: a stop that arrives through the I/O driver ends it.
    #[test]
    fn stops_when_running_flat_out() {
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let runtime = tokio::runtime::Builder::new_current_thread()
                .enable_all()
                .build()
                .unwrap();
            let summary = runtime.block_on(async {
                let mut flight = PointMass::new();
                // 2 ms of wall time per 10 ms step at 1000×: always far behind
                flight.busy_per_step = Duration::from_millis(2);
                let mut vehicle = vehicle_at_speedup(&mut flight, 1000.0);
                let mut links = Links::open(
                    &[EndpointSpec::Listen("127.0.0.1:0".parse().unwrap())],
                    1,
                    COMPONENT_ID,
                    None,
                )
                .await
                .unwrap();
                // The stop comes through the I/O driver, as a signal does.
                let stop_socket = UdpSocket::bind("127.0.0.1:0").await.unwrap();
                let stop_addr = stop_socket.local_addr().unwrap();
                std::thread::spawn(move || {
                    std::thread::sleep(Duration::from_millis(300));
                    let s = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
                    s.send_to(b"stop", stop_addr).unwrap();
                });
                run(&mut flight, &mut vehicle, &mut links, async move {
                    let mut buf = [0u8; 8];
                    let _ = stop_socket.recv_from(&mut buf).await;
                })
                .await
                .unwrap()
            });
            let _ = tx.send(summary);
        });
        let summary = rx
            .recv_timeout(Duration::from_secs(10))
            .expect("the loop did not stop");
        assert!(
            summary.wall_time_s < 2.0,
            "stopped after {} s",
            summary.wall_time_s
        );
        // It stepped (at 2 ms per step against 10 µs allowed it is behind from the first
        // step on); how many steps the 300 ms allow depends on the machine's load.
        assert!(summary.sim_time_s > 0.0, "ran {} s", summary.sim_time_s);
    }
}
