//! The LPV model file: JSON, versioned by `format_version`, read through one migration per
//! older version into the model the program holds ([`LpvModel`]).
//!
//! - Version 2 ([`FORMAT_VERSION`], written): `format_version`, the provenance, the grid axes,
//!   the state and input names, and per node X0, U0, A and B (matrices as row arrays), the
//!   trim slopes below and above the node and the 18-state flap tables with their rotor
//!   trim's slopes; every section is required.
//! - Version 1 (no `format_version`): the same fields, but the trim slopes and the flap tables
//!   optional (files written before them). Read by [`migrate_v1`]: a model without them
//!   interpolates its trims bilinearly and flies its 9-state tables; it cannot be written as
//!   version 2 ([`LpvError::Incomplete`]).
//!
//! A file's numbers come back to the last bit or the next one (serde_json's float parsing);
//! its shapes and names are checked on reading, then the model is validated
//! ([`LpvModel::validate`]).

use super::model::{FlapTables, INPUTS, LpvError, LpvModel, Node, Provenance, STATES, Slopes};
use crate::controls::Controls;
use crate::flap_model::{self, ROTOR_STATES};
use crate::linearize::RIGID_BODY_STATE_NAMES;
use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

/// The version this program writes.
pub const FORMAT_VERSION: u64 = 2;

/// A matrix as row arrays.
type Rows = Vec<Vec<f64>>;

/// Slopes below and above a node, as written.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
struct FileSlopes {
    below: Vec<f64>,
    above: Vec<f64>,
}

impl FileSlopes {
    fn is_empty(&self) -> bool {
        self.below.is_empty() && self.above.is_empty()
    }
}

/// The flap tables of a node, as written (version 2: slopes required).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct FileFlap {
    x0: Vec<f64>,
    x0_per_m_s: FileSlopes,
    a: Rows,
    b: Rows,
}

/// A node as written in version 2.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct FileNode {
    airspeed_m_s: f64,
    rotor_speed_rad_s: f64,
    x0: Vec<f64>,
    u0: Vec<f64>,
    a: Rows,
    b: Rows,
    x0_per_m_s: FileSlopes,
    u0_per_m_s: FileSlopes,
    flap: FileFlap,
}

/// A version-2 file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct FileV2 {
    format_version: u64,
    provenance: Provenance,
    airspeed_m_s: Vec<f64>,
    rotor_speed_rad_s: Vec<f64>,
    state_names: Vec<String>,
    input_names: Vec<String>,
    nodes: Vec<FileNode>,
}

/// The flap tables of a version-1 node (slopes optional).
#[derive(Debug, Clone, PartialEq, Deserialize)]
struct FlapV1 {
    x0: Vec<f64>,
    #[serde(default)]
    x0_per_m_s: FileSlopes,
    a: Rows,
    b: Rows,
}

/// A version-1 node: slopes and flap tables optional.
#[derive(Debug, Clone, PartialEq, Deserialize)]
struct NodeV1 {
    airspeed_m_s: f64,
    rotor_speed_rad_s: f64,
    x0: Vec<f64>,
    u0: Vec<f64>,
    a: Rows,
    b: Rows,
    #[serde(default)]
    x0_per_m_s: FileSlopes,
    #[serde(default)]
    u0_per_m_s: FileSlopes,
    #[serde(default)]
    flap: Option<FlapV1>,
}

/// A version-1 file (no `format_version`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
struct FileV1 {
    provenance: Provenance,
    airspeed_m_s: Vec<f64>,
    rotor_speed_rad_s: Vec<f64>,
    state_names: Vec<String>,
    input_names: Vec<String>,
    nodes: Vec<NodeV1>,
}

/// The expected state and input names.
fn names() -> (Vec<String>, Vec<String>) {
    (
        RIGID_BODY_STATE_NAMES
            .iter()
            .map(|s| s.to_string())
            .collect(),
        Controls::NAMES.iter().map(|n| format!("{n}_rad")).collect(),
    )
}

fn shape(what: String) -> LpvError {
    LpvError::Shape { what }
}

/// A vector of `N` from `v`, or an error naming `what`.
fn vector<const N: usize>(v: &[f64], what: &str) -> Result<SVector<f64, N>, LpvError> {
    if v.len() != N {
        return Err(shape(format!(
            "{what} has {} entries, expected {N}",
            v.len()
        )));
    }
    Ok(SVector::from_column_slice(v))
}

/// An R×C matrix from rows, or an error naming `what`.
fn matrix<const R: usize, const C: usize>(
    rows: &Rows,
    what: &str,
) -> Result<SMatrix<f64, R, C>, LpvError> {
    if rows.len() != R || rows.iter().any(|r| r.len() != C) {
        return Err(shape(format!("{what} is not {R}×{C}")));
    }
    Ok(SMatrix::from_fn(|r, c| rows[r][c]))
}

/// Slopes of `N`, None when absent.
fn slopes<const N: usize>(s: &FileSlopes, what: &str) -> Result<Option<Slopes<N>>, LpvError> {
    if s.is_empty() {
        return Ok(None);
    }
    Ok(Some(Slopes {
        below: vector(&s.below, &format!("{what}.below"))?,
        above: vector(&s.above, &format!("{what}.above"))?,
    }))
}

fn rows<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> Rows {
    m.row_iter().map(|r| r.iter().copied().collect()).collect()
}

fn file_slopes<const N: usize>(s: &Option<Slopes<N>>, what: &str) -> Result<FileSlopes, LpvError> {
    let s = s.as_ref().ok_or_else(|| LpvError::Incomplete {
        what: format!("no {what}"),
    })?;
    Ok(FileSlopes {
        below: s.below.iter().copied().collect(),
        above: s.above.iter().copied().collect(),
    })
}

/// A version-1 file's content as the model: the form of every version-1 file; its absent
/// sections stay absent.
fn migrate_v1(f: FileV1) -> Result<LpvModel, LpvError> {
    if (f.state_names.clone(), f.input_names.clone()) != names() {
        return Err(shape(format!(
            "states {:?} and inputs {:?}, expected {:?} and {:?}",
            f.state_names,
            f.input_names,
            names().0,
            names().1
        )));
    }
    let mut nodes = Vec::with_capacity(f.nodes.len());
    for (k, n) in f.nodes.iter().enumerate() {
        let at = |field: &str| format!("node {k} (V {} m/s): {field}", n.airspeed_m_s);
        let flap = match &n.flap {
            Some(fl) => Some(FlapTables {
                x0: vector::<ROTOR_STATES>(&fl.x0, &at("flap.x0"))?,
                x0_per_m_s: slopes(&fl.x0_per_m_s, &at("flap.x0_per_m_s"))?,
                a: matrix::<{ flap_model::STATES }, { flap_model::STATES }>(&fl.a, &at("flap.a"))?,
                b: matrix::<{ flap_model::STATES }, INPUTS>(&fl.b, &at("flap.b"))?,
            }),
            None => None,
        };
        nodes.push(Node {
            airspeed_m_s: n.airspeed_m_s,
            rotor_speed_rad_s: n.rotor_speed_rad_s,
            x0: vector::<STATES>(&n.x0, &at("x0"))?,
            u0: vector::<INPUTS>(&n.u0, &at("u0"))?,
            a: matrix::<STATES, STATES>(&n.a, &at("a"))?,
            b: matrix::<STATES, INPUTS>(&n.b, &at("b"))?,
            x0_per_m_s: slopes(&n.x0_per_m_s, &at("x0_per_m_s"))?,
            u0_per_m_s: slopes(&n.u0_per_m_s, &at("u0_per_m_s"))?,
            flap,
        });
    }
    Ok(LpvModel {
        provenance: f.provenance,
        airspeed_m_s: f.airspeed_m_s,
        rotor_speed_rad_s: f.rotor_speed_rad_s,
        nodes,
    })
}

/// A version-2 file's content as the model: as version 1's, every section present.
fn read_v2(f: FileV2) -> Result<LpvModel, LpvError> {
    migrate_v1(FileV1 {
        provenance: f.provenance,
        airspeed_m_s: f.airspeed_m_s,
        rotor_speed_rad_s: f.rotor_speed_rad_s,
        state_names: f.state_names,
        input_names: f.input_names,
        nodes: f
            .nodes
            .into_iter()
            .map(|n| NodeV1 {
                airspeed_m_s: n.airspeed_m_s,
                rotor_speed_rad_s: n.rotor_speed_rad_s,
                x0: n.x0,
                u0: n.u0,
                a: n.a,
                b: n.b,
                x0_per_m_s: n.x0_per_m_s,
                u0_per_m_s: n.u0_per_m_s,
                flap: Some(FlapV1 {
                    x0: n.flap.x0,
                    x0_per_m_s: n.flap.x0_per_m_s,
                    a: n.flap.a,
                    b: n.flap.b,
                }),
            })
            .collect(),
    })
}

/// The version-2 file of a model.
fn to_file(m: &LpvModel) -> Result<FileV2, LpvError> {
    let (state_names, input_names) = names();
    let mut nodes = Vec::with_capacity(m.nodes.len());
    for n in &m.nodes {
        let f = n.flap.as_ref().ok_or_else(|| LpvError::Incomplete {
            what: "no flap tables".into(),
        })?;
        nodes.push(FileNode {
            airspeed_m_s: n.airspeed_m_s,
            rotor_speed_rad_s: n.rotor_speed_rad_s,
            x0: n.x0.iter().copied().collect(),
            u0: n.u0.iter().copied().collect(),
            a: rows(&n.a),
            b: rows(&n.b),
            x0_per_m_s: file_slopes(&n.x0_per_m_s, "trim slopes")?,
            u0_per_m_s: file_slopes(&n.u0_per_m_s, "trim slopes")?,
            flap: FileFlap {
                x0: f.x0.iter().copied().collect(),
                x0_per_m_s: file_slopes(&f.x0_per_m_s, "rotor trim slopes")?,
                a: rows(&f.a),
                b: rows(&f.b),
            },
        });
    }
    Ok(FileV2 {
        format_version: FORMAT_VERSION,
        provenance: m.provenance.clone(),
        airspeed_m_s: m.airspeed_m_s.clone(),
        rotor_speed_rad_s: m.rotor_speed_rad_s.clone(),
        state_names,
        input_names,
        nodes,
    })
}

fn json(e: serde_json::Error) -> LpvError {
    LpvError::Json(e.to_string())
}

/// The format version of a parsed file: 1 without `format_version`; an error for a version
/// this program does not know.
fn version_of(value: &serde_json::Value) -> Result<u64, LpvError> {
    match value.get("format_version") {
        None => Ok(1),
        Some(v) => match v.as_u64() {
            Some(n @ 1..=FORMAT_VERSION) => Ok(n),
            found => Err(LpvError::UnsupportedVersion {
                found: found.unwrap_or(0),
                supported: FORMAT_VERSION,
            }),
        },
    }
}

/// The format version of a model file's text (1 without `format_version`).
pub fn format_version(text: &str) -> Result<u64, LpvError> {
    version_of(&serde_json::from_str(text).map_err(json)?)
}

impl LpvModel {
    /// Reads a model file of any version this program knows, and validates the model.
    pub fn from_json(text: &str) -> Result<LpvModel, LpvError> {
        let value: serde_json::Value = serde_json::from_str(text).map_err(json)?;
        let model = match version_of(&value)? {
            1 => migrate_v1(serde_json::from_value(value).map_err(json)?)?,
            _ => read_v2(serde_json::from_value(value).map_err(json)?)?,
        };
        model.validate()?;
        Ok(model)
    }

    /// The model as a version-2 file, pretty (for people) or compact.
    pub fn to_json(&self, pretty: bool) -> Result<String, LpvError> {
        let file = to_file(self)?;
        let text = if pretty {
            serde_json::to_string_pretty(&file)
        } else {
            serde_json::to_string(&file)
        };
        Ok(text.expect("an LPV model of finite numbers serialises"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lpv::model::dynamic;
    use crate::lpv::model::tests::synthetic;
    use crate::stitching;

    /// The synthetic model with trim slopes and flap tables on every node (as a build writes).
    fn complete() -> LpvModel {
        let mut m = synthetic(vec![28.0, 33.0]);
        for (k, n) in m.nodes.iter_mut().enumerate() {
            let slope = |i: usize| 0.01 * (k + i) as f64;
            n.x0_per_m_s = Some(Slopes {
                below: SVector::from_fn(|i, _| slope(i)),
                above: SVector::from_fn(|i, _| -slope(i)),
            });
            n.u0_per_m_s = Some(Slopes {
                below: SVector::from_fn(|i, _| slope(i + 1)),
                above: SVector::from_fn(|i, _| slope(i + 2)),
            });
            let x0 = SVector::from_fn(|i, _| 0.001 * (k * 10 + i) as f64);
            let mut flap = FlapTables {
                x0,
                x0_per_m_s: Some(Slopes {
                    below: x0,
                    above: 2.0 * x0,
                }),
                a: SMatrix::from_fn(|r, c| (r as f64 - c as f64) * 0.1 + k as f64),
                b: SMatrix::from_fn(|r, c| (r + c) as f64 * 0.01),
            };
            let a = stitching::with_gravity_attitude(&dynamic(&flap.a), &flap.point_trim(n));
            flap.a = SMatrix::from_fn(|r, c| a[(r, c)]);
            n.flap = Some(flap);
        }
        m.validate().unwrap();
        m
    }

    /// Equal to the last bit or the next one (serde_json's default float parsing).
    fn close(a: &LpvModel, b: &LpvModel) -> bool {
        let near = |x: &[f64], y: &[f64]| {
            x.len() == y.len()
                && x.iter()
                    .zip(y)
                    .all(|(x, y)| (x - y).abs() <= 2.0 * f64::EPSILON * x.abs())
        };
        let slopes = |x: &Option<Slopes<9>>, y: &Option<Slopes<9>>| match (x, y) {
            (Some(x), Some(y)) => {
                near(x.below.as_slice(), y.below.as_slice())
                    && near(x.above.as_slice(), y.above.as_slice())
            }
            (None, None) => true,
            _ => false,
        };
        a.provenance == b.provenance
            && a.airspeed_m_s == b.airspeed_m_s
            && a.rotor_speed_rad_s == b.rotor_speed_rad_s
            && a.nodes.len() == b.nodes.len()
            && a.nodes.iter().zip(&b.nodes).all(|(n, o)| {
                near(n.x0.as_slice(), o.x0.as_slice())
                    && near(n.u0.as_slice(), o.u0.as_slice())
                    && near(n.a.as_slice(), o.a.as_slice())
                    && near(n.b.as_slice(), o.b.as_slice())
                    && slopes(&n.x0_per_m_s, &o.x0_per_m_s)
                    && n.u0_per_m_s.is_some() == o.u0_per_m_s.is_some()
                    && match (&n.flap, &o.flap) {
                        (Some(f), Some(g)) => {
                            near(f.x0.as_slice(), g.x0.as_slice())
                                && slopes(&f.x0_per_m_s, &g.x0_per_m_s)
                                && near(f.a.as_slice(), g.a.as_slice())
                                && near(f.b.as_slice(), g.b.as_slice())
                        }
                        (None, None) => true,
                        _ => false,
                    }
            })
    }

    /// The text of a version-1 file of `m`: no `format_version`, and without `sections` on
    /// any node (the optional ones of version 1).
    fn version_1(m: &LpvModel, sections: &[&str]) -> String {
        let mut v: serde_json::Value = serde_json::from_str(&m.to_json(false).unwrap()).unwrap();
        v.as_object_mut().unwrap().remove("format_version");
        for n in v["nodes"].as_array_mut().unwrap() {
            for s in sections {
                n.as_object_mut().unwrap().remove(*s);
            }
        }
        v.to_string()
    }

    #[test]
    fn a_written_file_is_version_2_and_reads_back_equal() {
        let m = complete();
        for pretty in [true, false] {
            let text = m.to_json(pretty).unwrap();
            assert_eq!(format_version(&text).unwrap(), 2);
            assert!(
                text.contains("\"format_version\":2") || text.contains("\"format_version\": 2")
            );
            assert!(close(&LpvModel::from_json(&text).unwrap(), &m));
        }
    }

    /// A version-1 file with every section migrates to the same model; one written before the
    /// slopes and flap tables to a model without them, which reads but cannot be written as
    /// version 2.
    #[test]
    fn version_1_files_are_read_through_the_migration() {
        let m = complete();
        let full = version_1(&m, &[]);
        assert!(!full.contains("format_version"));
        assert_eq!(format_version(&full).unwrap(), 1);
        assert!(close(&LpvModel::from_json(&full).unwrap(), &m));
        let old = version_1(&m, &["x0_per_m_s", "u0_per_m_s", "flap"]);
        let read = LpvModel::from_json(&old).unwrap();
        assert!(!read.has_flap() && !read.has_trim_slopes());
        let mut expect = m.clone();
        for n in &mut expect.nodes {
            (n.x0_per_m_s, n.u0_per_m_s, n.flap) = (None, None, None);
        }
        assert!(close(&read, &expect));
        assert!(matches!(
            read.to_json(true),
            Err(LpvError::Incomplete { .. })
        ));
        // Version 2 requires every section.
        let mut v: serde_json::Value = serde_json::from_str(&m.to_json(false).unwrap()).unwrap();
        v["nodes"][0].as_object_mut().unwrap().remove("flap");
        assert!(matches!(
            LpvModel::from_json(&v.to_string()),
            Err(LpvError::Json(_))
        ));
    }

    #[test]
    fn bad_versions_shapes_and_attitude_columns_are_refused() {
        let m = complete();
        let mut v: serde_json::Value = serde_json::from_str(&m.to_json(false).unwrap()).unwrap();
        v["format_version"] = 3.into();
        assert_eq!(
            LpvModel::from_json(&v.to_string()),
            Err(LpvError::UnsupportedVersion {
                found: 3,
                supported: 2
            })
        );
        let mut v: serde_json::Value = serde_json::from_str(&m.to_json(false).unwrap()).unwrap();
        v["nodes"][3]["a"][2].as_array_mut().unwrap().pop();
        match LpvModel::from_json(&v.to_string()) {
            Err(LpvError::Shape { what }) => assert!(
                what.contains("node 3") && what.contains("a is not 9×9"),
                "{what}"
            ),
            other => panic!("expected a refusal, got {other:?}"),
        }
        assert!(matches!(LpvModel::from_json("{"), Err(LpvError::Json(_))));
        // A force depending on the attitude other than by gravity: refused, naming the entry.
        let mut bad = m.clone();
        bad.nodes[2].a[(1, 6)] += 1e-3;
        match LpvModel::from_json(&bad.to_json(true).unwrap()) {
            Err(LpvError::Shape { what }) => assert!(what.contains("a[1][6]"), "{what}"),
            other => panic!("expected a refusal, got {other:?}"),
        }
    }
}
