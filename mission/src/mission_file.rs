//! Mission files: the `QGC WPL 110` waypoint text format (read and written; MAVProxy's and
//! pymavlink's `wp save/load`, Mission Planner's `.waypoints`) and QGroundControl's `.plan`
//! JSON (read). Missions read from a file are validated like an upload ([`Mission::validate`]).
//!
//! WPL 110: a `QGC WPL 110` header line, then one item per line, fields separated by tabs (any
//! whitespace is accepted): `seq current frame command p1 p2 p3 p4 x y z autocontinue`, with x
//! and y in degrees for the global frames. Blank lines are skipped. Seq 0 is home.
//!
//! `.plan`: `mission.items` holds `SimpleItem`s (`command`, `frame`, `params` [7] with `null`
//! for NaN, `autoContinue`, `doJumpId`); `mission.plannedHomePosition` [lat, lon, alt AMSL]
//! becomes item 0. A `DO_JUMP`'s param1 names the target's `doJumpId`, as QGroundControl writes
//! it, and is turned into the target's seq. Complex items (surveys, corridors, structure scans)
//! are refused: they are expanded into waypoints only by QGroundControl itself.

use crate::dialect::{MavCmd, MavFrame};
use crate::geo::Geodetic;
use crate::plan::{Mission, MissionItem, MissionRejection, xy_from_int, xy_to_int};
use num_traits::FromPrimitive;
use serde_json::Value;
use std::fmt::Write as _;
use std::path::Path;
use thiserror::Error;

/// The first line of a WPL 110 file.
pub const WPL_HEADER: &str = "QGC WPL 110";

/// Why a mission file cannot be read.
#[derive(Debug, Error)]
pub enum MissionFileError {
    #[error("cannot read mission file {path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error(
        "mission file {path}: neither a WPL 110 file (first line `{WPL_HEADER}`) nor a QGC .plan (JSON)"
    )]
    UnknownFormat { path: String },
    /// A WPL line that does not parse, with its line number (1-based) and the field.
    #[error("WPL line {line}: {message}")]
    Wpl { line: usize, message: String },
    /// A `.plan` that does not parse, naming the item (0-based index in `mission.items`) or key.
    #[error("QGC plan: {0}")]
    Plan(String),
    /// The items parse but do not make a valid mission.
    #[error("mission refused: {0}")]
    Invalid(#[from] MissionRejection),
}

/// Reads a WPL 110 or a QGC `.plan` file, chosen by its content (not its name).
pub fn load(path: &Path) -> Result<Mission, MissionFileError> {
    let text = std::fs::read_to_string(path).map_err(|source| MissionFileError::Io {
        path: path.display().to_string(),
        source,
    })?;
    let start = text.trim_start();
    if start.starts_with("QGC WPL") {
        parse_wpl(&text)
    } else if start.starts_with('{') {
        parse_plan(&text)
    } else {
        Err(MissionFileError::UnknownFormat {
            path: path.display().to_string(),
        })
    }
}

/// Parses WPL 110 text.
pub fn parse_wpl(text: &str) -> Result<Mission, MissionFileError> {
    let mut lines = text.lines().enumerate();
    let header = lines.by_ref().find(|(_, l)| !l.trim().is_empty());
    match header {
        Some((_, l)) if l.trim() == WPL_HEADER => {}
        Some((i, l)) => {
            return Err(MissionFileError::Wpl {
                line: i + 1,
                message: format!("header `{}`; expected `{WPL_HEADER}`", l.trim()),
            });
        }
        None => {
            return Err(MissionFileError::Wpl {
                line: 1,
                message: format!("empty file; expected `{WPL_HEADER}`"),
            });
        }
    }
    const NAMES: [&str; 12] = [
        "seq",
        "current",
        "frame",
        "command",
        "param1",
        "param2",
        "param3",
        "param4",
        "x (latitude)",
        "y (longitude)",
        "z (altitude)",
        "autocontinue",
    ];
    let mut items = Vec::new();
    for (i, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        let err = |message: String| MissionFileError::Wpl {
            line: i + 1,
            message,
        };
        let fields: Vec<&str> = line.split_whitespace().collect();
        if fields.len() != NAMES.len() {
            return Err(err(format!(
                "{} fields; expected {}",
                fields.len(),
                NAMES.len()
            )));
        }
        let int = |k: usize, max: u32| -> Result<u32, MissionFileError> {
            fields[k]
                .parse::<u32>()
                .ok()
                .filter(|v| *v <= max)
                .ok_or_else(|| {
                    err(format!(
                        "{} `{}` is not an integer 0..{max}",
                        NAMES[k], fields[k]
                    ))
                })
        };
        let float = |k: usize| -> Result<f64, MissionFileError> {
            fields[k]
                .parse::<f64>()
                .map_err(|_| err(format!("{} `{}` is not a number", NAMES[k], fields[k])))
        };
        let frame_n = int(2, u32::from(u8::MAX))?;
        let frame = MavFrame::from_u32(frame_n)
            .ok_or_else(|| err(format!("frame {frame_n} is not a MAVLink frame")))?;
        let command_n = int(3, u32::from(u16::MAX))?;
        let command = MavCmd::from_u32(command_n)
            .ok_or_else(|| err(format!("command {command_n} is not a MAVLink command")))?;
        let xy = |k: usize| -> Result<i32, MissionFileError> {
            xy_to_int(frame, float(k)?)
                .ok_or_else(|| err(format!("{} `{}` out of range", NAMES[k], fields[k])))
        };
        items.push(MissionItem {
            seq: int(0, u32::from(u16::MAX))? as u16,
            current: int(1, 1)? as u8,
            frame,
            command,
            param1: float(4)? as f32,
            param2: float(5)? as f32,
            param3: float(6)? as f32,
            param4: float(7)? as f32,
            x: xy(8)?,
            y: xy(9)?,
            z: float(10)? as f32,
            autocontinue: int(11, 1)? as u8,
        });
    }
    Ok(Mission::validate(items)?)
}

/// Writes a mission as WPL 110 text: latitude and longitude with 7 decimals (exactly the
/// stored integers), parameters and altitude as the shortest text that reads back to the same
/// `f32`; [`parse_wpl`] gives the same mission back.
pub fn to_wpl(m: &Mission) -> String {
    let mut s = format!("{WPL_HEADER}\n");
    for it in m.items() {
        let xy = |v: i32| {
            let f = xy_from_int(it.frame, v);
            if crate::plan::is_global_frame(it.frame) {
                format!("{f:.7}")
            } else {
                format!("{f}")
            }
        };
        let _ = writeln!(
            s,
            "{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}",
            it.seq,
            it.current,
            it.frame as u32,
            it.command as u32,
            it.param1,
            it.param2,
            it.param3,
            it.param4,
            xy(it.x),
            xy(it.y),
            it.z,
            it.autocontinue
        );
    }
    s
}

/// Parses a QGroundControl `.plan` (JSON).
pub fn parse_plan(text: &str) -> Result<Mission, MissionFileError> {
    let plan_err = MissionFileError::Plan;
    let root: Value = serde_json::from_str(text).map_err(|e| plan_err(format!("not JSON: {e}")))?;
    if let Some(t) = root.get("fileType")
        && t != "Plan"
    {
        return Err(plan_err(format!("fileType {t}; expected \"Plan\"")));
    }
    let mission = root
        .get("mission")
        .ok_or_else(|| plan_err("no `mission` object".into()))?;
    let home = mission
        .get("plannedHomePosition")
        .and_then(Value::as_array)
        .filter(|a| a.len() == 3)
        .ok_or_else(|| plan_err("`mission.plannedHomePosition` must be [lat, lon, alt]".into()))?;
    let home_f = |k: usize, name: &str| {
        home[k].as_f64().ok_or_else(|| {
            plan_err(format!(
                "`mission.plannedHomePosition` {name} is not a number"
            ))
        })
    };
    let (lat, lon, alt) = (
        home_f(0, "latitude")?,
        home_f(1, "longitude")?,
        home_f(2, "altitude")?,
    );
    let global = MavFrame::MAV_FRAME_GLOBAL;
    let home_xy = |v: f64, name: &str| {
        xy_to_int(global, v).ok_or_else(|| {
            plan_err(format!(
                "`mission.plannedHomePosition` {name} {v} out of range"
            ))
        })
    };
    home_xy(lat, "latitude")?;
    home_xy(lon, "longitude")?;
    let mut items = vec![Mission::home_item(&Geodetic {
        lat_deg: lat,
        lon_deg: lon,
        alt_m: alt,
    })];
    let list = mission
        .get("items")
        .and_then(Value::as_array)
        .ok_or_else(|| plan_err("no `mission.items` array".into()))?;
    if list.len() >= usize::from(u16::MAX) {
        return Err(plan_err(format!(
            "{} items; at most {}",
            list.len(),
            u16::MAX - 1
        )));
    }
    // doJumpId → seq, for DO_JUMP targets.
    let mut jump_ids = Vec::new();
    for (i, v) in list.iter().enumerate() {
        let seq = i as u16 + 1;
        let e = |m: String| plan_err(format!("item {i}: {m}"));
        match v.get("type").and_then(Value::as_str) {
            Some("SimpleItem") => {}
            Some(other) => {
                return Err(e(format!(
                    "type `{other}` not supported (only SimpleItem; expand complex items to waypoints first)"
                )));
            }
            None => return Err(e("no `type`".into())),
        }
        let uint = |key: &str, max: u64| {
            v.get(key)
                .and_then(Value::as_u64)
                .filter(|n| *n <= max)
                .ok_or_else(|| e(format!("`{key}` must be an integer 0..{max}")))
        };
        let command_n = uint("command", u64::from(u16::MAX))? as u32;
        let command = MavCmd::from_u32(command_n)
            .ok_or_else(|| e(format!("command {command_n} is not a MAVLink command")))?;
        let frame_n = uint("frame", u64::from(u8::MAX))? as u32;
        let frame = MavFrame::from_u32(frame_n)
            .ok_or_else(|| e(format!("frame {frame_n} is not a MAVLink frame")))?;
        let params = v
            .get("params")
            .and_then(Value::as_array)
            .filter(|p| p.len() == 7)
            .ok_or_else(|| e("`params` must be an array of 7 numbers (or null)".into()))?;
        let mut p = [f64::NAN; 7];
        for (k, pv) in params.iter().enumerate() {
            p[k] = match pv {
                Value::Null => f64::NAN,
                other => other
                    .as_f64()
                    .ok_or_else(|| e(format!("params[{k}] `{other}` is not a number or null")))?,
            };
        }
        let autocontinue = match v.get("autoContinue") {
            None => true,
            Some(b) => b
                .as_bool()
                .ok_or_else(|| e("`autoContinue` must be true or false".into()))?,
        };
        if let Some(id) = v.get("doJumpId") {
            let id = id
                .as_u64()
                .ok_or_else(|| e("`doJumpId` must be a non-negative integer".into()))?;
            jump_ids.push((id, seq));
        }
        let xy = |k: usize, name: &str| {
            if p[k].is_nan() {
                return Ok(0);
            }
            xy_to_int(frame, p[k])
                .ok_or_else(|| e(format!("params[{k}] ({name}) {} out of range", p[k])))
        };
        items.push(MissionItem {
            seq,
            frame,
            command,
            current: 0,
            autocontinue: u8::from(autocontinue),
            param1: p[0] as f32,
            param2: p[1] as f32,
            param3: p[2] as f32,
            param4: p[3] as f32,
            x: xy(4, "latitude")?,
            y: xy(5, "longitude")?,
            z: p[6] as f32,
        });
    }
    for (i, it) in items.iter_mut().enumerate().skip(1) {
        if it.command == MavCmd::MAV_CMD_DO_JUMP {
            let id = it.param1;
            let target = jump_ids
                .iter()
                .find(|(jid, _)| id >= 0.0 && *jid as f32 == id)
                .map(|(_, seq)| *seq)
                .ok_or_else(|| {
                    plan_err(format!(
                        "item {}: DO_JUMP to doJumpId {id}, which no item has",
                        i - 1
                    ))
                })?;
            it.param1 = f32::from(target);
        }
    }
    Ok(Mission::validate(items)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dialect::MavMissionResult;

    const WPL: &str = "QGC WPL 110
0\t1\t0\t16\t0\t0\t0\t0\t45.0000000\t7.0000000\t300.000000\t1
1\t0\t3\t22\t0\t0\t0\t0\t0\t0\t20\t1
2\t0\t3\t16\t2\t5\t0\tnan\t45.0009000\t7.0012700\t30.5\t1
3\t0\t2\t178\t1\t25\t-1\t0\t0\t0\t0\t1
4\t0\t2\t177\t2\t1\t0\t0\t0\t0\t0\t1
5\t0\t3\t21\t0\t0\t0\t0\t0\t0\t0\t1
";

    #[test]
    fn wpl_parses_and_round_trips() {
        let m = parse_wpl(WPL).unwrap();
        assert_eq!(m.len(), 6);
        let wp = m.items()[2];
        assert_eq!(
            (wp.command, wp.frame),
            (
                MavCmd::MAV_CMD_NAV_WAYPOINT,
                MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT
            )
        );
        assert_eq!(
            (wp.x, wp.y, wp.z, wp.param1, wp.param2),
            (450_009_000, 70_012_700, 30.5, 2.0, 5.0)
        );
        assert!(wp.param4.is_nan());
        assert_eq!(m.items()[0].current, 1);
        assert_eq!(m.items()[4].param1, 2.0);
        let text = to_wpl(&m);
        let back = parse_wpl(&text).unwrap();
        assert_eq!(back.opaque_id(), m.opaque_id(), "{text}");
        assert_eq!(to_wpl(&back), text);
    }

    #[test]
    fn wpl_errors_name_the_line_and_field() {
        let bad_header = parse_wpl("QGC WPL 100\n").unwrap_err();
        assert!(bad_header.to_string().contains("line 1"), "{bad_header}");
        let short = WPL.replace("1\t0\t3\t22\t0\t0\t0\t0\t0\t0\t20\t1", "1\t0\t3\t22\t0\t0");
        let e = parse_wpl(&short).unwrap_err();
        assert!(matches!(e, MissionFileError::Wpl { line: 3, .. }), "{e}");
        let text = WPL.replace("45.0009000", "north");
        let e = parse_wpl(&text).unwrap_err().to_string();
        assert!(e.contains("line 4") && e.contains("x (latitude)"), "{e}");
        let text = WPL.replace("\t178\t", "\t60000\t");
        let e = parse_wpl(&text).unwrap_err().to_string();
        assert!(e.contains("line 5") && e.contains("command 60000"), "{e}");
        // Parsed but not flyable: the validation result names the item.
        let text = WPL.replace("\t25\t", "\t90\t");
        match parse_wpl(&text).unwrap_err() {
            MissionFileError::Invalid(r) => {
                assert_eq!(r.result, MavMissionResult::MAV_MISSION_INVALID_PARAM2);
                assert!(r.message.starts_with("item 3"), "{}", r.message);
            }
            e => panic!("expected a validation error, got {e}"),
        }
    }

    const PLAN: &str = r#"{
        "fileType": "Plan",
        "groundStation": "QGroundControl",
        "version": 1,
        "geoFence": { "circles": [], "polygons": [], "version": 2 },
        "rallyPoints": { "points": [], "version": 2 },
        "mission": {
            "cruiseSpeed": 15,
            "hoverSpeed": 5,
            "firmwareType": 3,
            "vehicleType": 4,
            "version": 2,
            "plannedHomePosition": [45.0, 7.0, 300.0],
            "items": [
                { "type": "SimpleItem", "command": 22, "frame": 3, "doJumpId": 1, "autoContinue": true,
                  "params": [0, 0, 0, null, 0, 0, 20], "Altitude": 20, "AltitudeMode": 1 },
                { "type": "SimpleItem", "command": 16, "frame": 3, "doJumpId": 2, "autoContinue": true,
                  "params": [0, 0, 0, null, 45.0009, 7.00127, 30] },
                { "type": "SimpleItem", "command": 16, "frame": 3, "doJumpId": 3, "autoContinue": true,
                  "params": [0, 0, 0, null, 45.0, 7.00127, 30] },
                { "type": "SimpleItem", "command": 177, "frame": 2, "doJumpId": 4, "autoContinue": true,
                  "params": [2, 3, 0, 0, 0, 0, 0] },
                { "type": "SimpleItem", "command": 20, "frame": 2, "doJumpId": 5, "autoContinue": true,
                  "params": [0, 0, 0, 0, 0, 0, 0] }
            ]
        }
    }"#;

    #[test]
    fn plan_parses_with_home_first_and_jump_ids_resolved() {
        let m = parse_plan(PLAN).unwrap();
        assert_eq!(m.len(), 6);
        let home = m.items()[0];
        assert_eq!(
            (home.x, home.y, home.z, home.frame),
            (450_000_000, 70_000_000, 300.0, MavFrame::MAV_FRAME_GLOBAL)
        );
        let takeoff = m.items()[1];
        assert_eq!(
            (takeoff.command, takeoff.z),
            (MavCmd::MAV_CMD_NAV_TAKEOFF, 20.0)
        );
        assert!(takeoff.param4.is_nan(), "null is NaN");
        assert_eq!((m.items()[2].x, m.items()[2].y), (450_009_000, 70_012_700));
        // doJumpId 2 is item 2 (the first waypoint).
        assert_eq!((m.items()[4].param1, m.items()[4].param2), (2.0, 3.0));
        assert_eq!(m.items()[5].command, MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH);
    }

    #[test]
    fn plan_errors_name_the_item_and_key() {
        let e = parse_plan(&PLAN.replace(
            r#""type": "SimpleItem", "command": 16, "frame": 3, "doJumpId": 3"#,
            r#""type": "ComplexItem", "command": 16, "frame": 3, "doJumpId": 3"#,
        ))
        .unwrap_err()
        .to_string();
        assert!(e.contains("item 2") && e.contains("ComplexItem"), "{e}");
        let e = parse_plan(&PLAN.replace(
            "[0, 0, 0, null, 45.0009, 7.00127, 30]",
            "[0, 0, 45.0009, 7.00127, 30]",
        ))
        .unwrap_err()
        .to_string();
        assert!(e.contains("item 1") && e.contains("params"), "{e}");
        let e = parse_plan(&PLAN.replace("[2, 3, 0, 0, 0, 0, 0]", "[9, 3, 0, 0, 0, 0, 0]"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("item 3") && e.contains("doJumpId 9"), "{e}");
        let e = parse_plan(&PLAN.replace("[45.0, 7.0, 300.0]", "[45.0, 7.0]"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("plannedHomePosition"), "{e}");
    }

    #[test]
    fn load_chooses_the_format_by_content() {
        let dir = std::env::temp_dir().join(format!("mission-file-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let wpl = dir.join("a.plan"); // the name does not decide
        std::fs::write(&wpl, WPL).unwrap();
        assert_eq!(load(&wpl).unwrap().len(), 6);
        let plan = dir.join("b.txt");
        std::fs::write(&plan, PLAN).unwrap();
        assert_eq!(load(&plan).unwrap().len(), 6);
        let other = dir.join("c.txt");
        std::fs::write(&other, "hello").unwrap();
        assert!(matches!(
            load(&other),
            Err(MissionFileError::UnknownFormat { .. })
        ));
        assert!(matches!(
            load(&dir.join("missing")),
            Err(MissionFileError::Io { .. })
        ));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
