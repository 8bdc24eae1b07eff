//! One OpenSim muscle into a muscle of this model (properties with OpenSim's class defaults).

use super::*;

/// Property `tag` of a muscle, or OpenSim 4.6's class default (noted in the report).
pub(super) fn prop(
    f: Node,
    tag: &str,
    default: Option<f64>,
    fname: &str,
    report: &mut ImportReport,
) -> Result<(f64, String)> {
    match text(f, tag) {
        Some(_) => Ok((float(f, tag)?, format!("{fname} {tag}"))),
        None => match default {
            Some(d) => {
                // Angles in degrees, as the model file and docs give them (the radians after).
                let value = if tag.contains("pennation") {
                    format!("{:.2}° ({d} rad)", d.to_degrees())
                } else {
                    d.to_string()
                };
                report.notes.push(format!(
                    "{fname}: {tag} absent, OpenSim 4.6 default {value} used"
                ));
                Ok((d, format!("{fname} {tag} absent: OpenSim 4.6 default")))
            }
            None => Err(err(format!("{fname}: missing <{tag}>"))),
        },
    }
}

// Long: one property read per field of the muscle spec, each with its OpenSim default and
// source text, in the spec's field order.
pub(super) fn muscle_spec(
    f: Node,
    class: &str,
    fname: &str,
    path: Vec<PathPointSpec>,
    report: &mut ImportReport,
) -> Result<MuscleSpec> {
    let name = fname.strip_suffix("_r").unwrap_or(fname).to_string();
    let mut p = |tag: &str, d: Option<f64>| prop(f, tag, d, fname, report);
    let (fmax, s_fmax) = p("max_isometric_force", None)?;
    let (lopt, s_lopt) = p("optimal_fiber_length", None)?;
    let (lts, s_lts) = p("tendon_slack_length", None)?;
    let (pen, s_pen) = p("pennation_angle_at_optimal", Some(0.0))?;
    let (vmax, s_vmax) = p("max_contraction_velocity", Some(10.0))?;
    let thelen = class == "Thelen2003Muscle";
    let (tau_a, s_tau_a) = p(
        "activation_time_constant",
        Some(if thelen {
            td::ACTIVATION_TIME_CONSTANT
        } else {
            0.01
        }),
    )?;
    let (tau_d, s_tau_d) = p(
        "deactivation_time_constant",
        Some(if thelen {
            td::DEACTIVATION_TIME_CONSTANT
        } else {
            0.04
        }),
    )?;
    let (min_act, s_min_act) = p("minimum_activation", Some(td::MINIMUM_ACTIVATION))?;
    let (max_pen, s_max_pen) = p("maximum_pennation_angle", Some(td::MAXIMUM_PENNATION_ANGLE))?;
    let (e0t, s_e0t, e0m, s_e0m, kpe, s_kpe, kact, s_kact, af, s_af, flen, s_flen, thr, s_thr);
    if thelen {
        (e0t, s_e0t) = p("FmaxTendonStrain", Some(td::FMAX_TENDON_STRAIN))?;
        (e0m, s_e0m) = p("FmaxMuscleStrain", Some(td::FMAX_MUSCLE_STRAIN))?;
        (kpe, s_kpe) = p("KshapePassive", Some(td::KSHAPE_PASSIVE))?;
        (kact, s_kact) = p("KshapeActive", Some(td::KSHAPE_ACTIVE))?;
        (af, s_af) = p("Af", Some(td::AF))?;
        (flen, s_flen) = p("Flen", Some(td::FLEN))?;
        (thr, s_thr) = p(
            "fv_linear_extrap_threshold",
            Some(td::FV_LINEAR_EXTRAP_THRESHOLD),
        )?;
    } else {
        // Millard2012EquilibriumMuscle: curve objects with their own parameters; the nearest
        // Thelen2003 parameters (docs/osim-import.md).
        let curve = |tag: &str, prop: &str| -> Option<f64> {
            child(f, tag).and_then(|c| float(c, prop).ok())
        };
        let tendon = curve("TendonForceLengthCurve", "strain_at_one_norm_force").unwrap_or(0.049);
        let passive = curve("FiberForceLengthCurve", "strain_at_one_norm_force").unwrap_or(0.7);
        let ecc = curve(
            "ForceVelocityCurve",
            "max_eccentric_velocity_force_multiplier",
        )
        .unwrap_or(1.4);
        e0t = tendon;
        s_e0t = format!("{fname} TendonForceLengthCurve strain_at_one_norm_force (Millard; Thelen tendon with the same strain at Fmax)");
        e0m = passive;
        s_e0m = format!("{fname} FiberForceLengthCurve strain_at_one_norm_force (Millard)");
        kpe = td::KSHAPE_PASSIVE;
        s_kpe = "Thelen2003 default KshapePassive (Millard's passive curve is a quintic Bezier; approximation)".into();
        kact = td::KSHAPE_ACTIVE;
        s_kact = "Thelen2003 default KshapeActive (Millard's active curve is a Bezier with a shallow ascending limb; approximation)".into();
        af = td::AF;
        s_af = "Thelen2003 default Af (Millard's force-velocity is a Bezier through concentric_slope_at_vmax etc.; approximation)".into();
        flen = ecc.max(1.0 + 1e-6);
        s_flen =
            format!("{fname} ForceVelocityCurve max_eccentric_velocity_force_multiplier (Millard)");
        thr = td::FV_LINEAR_EXTRAP_THRESHOLD;
        s_thr = "Thelen2003 default".into();
        report.unsupported.push(Unsupported {
            name: fname.to_string(),
            kind: class.to_string(),
            why: "Millard2012 curves (quintic Bezier active, passive, tendon and force-velocity \
                  curves, fibre damping) approximated by the Thelen2003 curve set with the \
                  same strains at Fmax and eccentric force limit; forces differ by up to ~10 % \
                  of Fmax (docs/osim-import.md)"
                .into(),
        });
    }
    let full_name = Some(fname.to_string());
    Ok(MuscleSpec {
        name,
        full_name,
        path,
        max_isometric_force: sn(fmax, s_fmax),
        optimal_fiber_length: sn(lopt, s_lopt),
        tendon_slack_length: sn(lts, s_lts),
        pennation_at_optimal_deg: sn(pen.to_degrees(), format!("{s_pen} ({pen} rad)")),
        max_contraction_velocity: sn(vmax, s_vmax),
        activation_time_constant: sn(tau_a, s_tau_a),
        deactivation_time_constant: sn(tau_d, s_tau_d),
        tendon_strain_at_max_force: sn(e0t, s_e0t),
        passive_strain_at_max_force: sn(e0m, s_e0m),
        passive_shape: sn(kpe, s_kpe),
        curve_set: Some(CurveSetName::Thelen2003),
        thelen2003: Some(Thelen2003Spec {
            kshape_active: Some(sn(kact, s_kact)),
            af: Some(sn(af, s_af)),
            flen: Some(sn(flen, s_flen)),
            fv_linear_extrap_threshold: Some(sn(thr, s_thr)),
            maximum_pennation_angle_deg: Some(sn(
                max_pen.to_degrees(),
                format!("{s_max_pen} ({max_pen} rad)"),
            )),
            minimum_activation: Some(sn(min_act, s_min_act)),
            notes: None,
        }),
        notes: None,
    })
}

/// A body point (body name, position in the body) in `O` at the import pose.
pub(super) type ToO<'a> = &'a dyn Fn(&str, &Vector3<f64>) -> Option<Vector3<f64>>;

/// What a path point needs from the import pose: coordinate values, the knee coordinate and
/// angle, and the map of a body point into `O`.
pub(super) struct PointContext<'a> {
    pub(super) knee_coord: Option<&'a String>,
    pub(super) knee_q: f64,
    pub(super) q: &'a dyn Fn(&str) -> f64,
    pub(super) to_o: ToO<'a>,
}

/// This model's frame carrying an OpenSim body (femur points are moved into the tibia).
pub(super) fn frame_of(b: &str) -> Option<&'static str> {
    match b {
        "tibia_r" | "femur_r" => Some("tibia"),
        "talus_r" => Some("talus"),
        "calcn_r" | "toes_r" => Some("foot"),
        _ => None,
    }
}

/// One path point of muscle `fname` in `O` at the import pose; `None` for a conditional point
/// that is inactive there. Moving points and points conditional on other coordinates than
/// the knee are evaluated once and listed in the report.
pub(super) fn path_point(
    p: Node,
    fname: &str,
    at: &PointContext,
    report: &mut ImportReport,
) -> Result<Option<PathPointSpec>> {
    let kind = p.tag_name().name();
    let pname = name_of(p);
    let b = last(text(p, "socket_parent_frame").unwrap_or("")).to_string();
    let mut loc = vec3_of(p, "location").unwrap_or_else(|_| Vector3::zeros());
    let mut note = String::new();
    match kind {
        "PathPoint" => {}
        "ConditionalPathPoint" => match conditional_point(p, fname, at, report)? {
            Some(n) => note = n,
            None => return Ok(None),
        },
        "MovingPathPoint" => {
            moving_point(p, fname, at, &mut loc, report)?;
            note = " (moving point evaluated at the import pose)".into();
        }
        other => {
            return Err(err(format!(
                "{fname}: path point class {other} is not supported"
            )))
        }
    }
    let pos = (at.to_o)(&b, &loc).expect("body checked above");
    let frame = frame_of(&b).expect("body checked above");
    let what = if b == "femur_r" {
        format!(
            "{pname} on femur_r, moved into tibia_r at knee angle {:.6} rad (knee CustomJoint){note}",
 at.knee_q
        )
    } else {
        format!("{pname} on {b}{note}")
    };
    Ok(Some(PathPointSpec {
        frame: frame.into(),
        position: sv(pos, what),
        notes: None,
    }))
}

/// A ConditionalPathPoint: the note for its spec, or `None` when it is inactive at the import
/// pose (noted in the report); conditional on another coordinate than the knee: reported.
fn conditional_point(
    p: Node,
    fname: &str,
    at: &PointContext,
    report: &mut ImportReport,
) -> Result<Option<String>> {
    let (kind, pname) = (p.tag_name().name(), name_of(p));
    let cname = last(text(p, "socket_coordinate").unwrap_or("")).to_string();
    let r = range_of(p)
        .map_err(|e| err(format!("{fname}: {}", message_of(e))))?
        .ok_or_else(|| err(format!("{fname}: {kind} {pname}: missing <range>")))?;
    let v = (at.q)(&cname);
    if Some(&cname) != at.knee_coord {
        report.unsupported.push(Unsupported {
            name: format!("{fname}/{pname}"),
            kind: kind.into(),
            why: format!(
                "conditional on {cname}, not the knee: evaluated once at \
                 {cname} = {v} rad"
            ),
        });
    }
    if !(r[0] <= v && v <= r[1]) {
        report.notes.push(format!(
            "{fname}/{pname}: conditional point left out: {cname} = {v} rad at the \
             import pose is outside its range [{}, {}] rad",
            r[0], r[1]
        ));
        return Ok(None);
    }
    Ok(Some(format!(
        " (conditional point, active for {cname} in [{}, {}] rad)",
        r[0], r[1]
    )))
}

/// A MovingPathPoint's location at the import pose into `loc`; moving with other
/// coordinates than the knee: reported.
fn moving_point(
    p: Node,
    fname: &str,
    at: &PointContext,
    loc: &mut Vector3<f64>,
    report: &mut ImportReport,
) -> Result<()> {
    let (kind, pname) = (p.tag_name().name(), name_of(p));
    let mut coords = Vec::new();
    for (k, tag) in ["x_location", "y_location", "z_location"]
        .iter()
        .enumerate()
    {
        if let Some(fnode) = child(p, tag).and_then(|n| n.children().find(|c| c.is_element())) {
            let func = parse_func(fnode)?;
            let cn = last(text(p, &format!("socket_{tag}_coordinate")).unwrap_or("")).to_string();
            loc[k] = func.eval((at.q)(&cn));
            coords.push(cn);
        }
    }
    let off_knee: Vec<&String> = coords
        .iter()
        .filter(|c| Some(*c) != at.knee_coord)
        .collect();
    if !off_knee.is_empty() {
        report.unsupported.push(Unsupported {
            name: format!("{fname}/{pname}"),
            kind: kind.into(),
            why: format!(
                "moves with {off_knee:?}, which this model does not have as a \
                 path coordinate: fixed at its position for the import pose"
            ),
        });
    }
    Ok(())
}

/// Every muscle of the file's ForceSet that crosses the ankle or subtalar joint, its path in
/// `O` at the import pose (`at`); what is left out, and why, goes into the report.
// Long: one pass over the ForceSet that sorts each force into imported, not crossing,
// or unsupported, with the report's reason written where the decision is made.
pub(super) fn import_muscles(
    model: Node,
    foot_coords: &[String],
    at: &PointContext,
    report: &mut ImportReport,
) -> Result<Vec<MuscleSpec>> {
    let mut muscles = Vec::new();
    for f in set_objects(model, "ForceSet") {
        let class = f.tag_name().name();
        let fname = name_of(f);
        let gp = child(f, "GeometryPath");
        let Some(gp) = gp else {
            // A force without a path: flag it when it acts on the foot's coordinates or bodies.
            if mentions_foot(f, foot_coords) {
                report.unsupported.push(Unsupported {
                    name: fname,
                    kind: class.to_string(),
                    why: "force class not modelled; it acts on the ankle, subtalar or mtp \
                          coordinates or the foot bodies and was left out"
                        .into(),
                });
            }
            continue;
        };
        // Path points.
        let pts_node = child(gp, "PathPointSet").and_then(|s| child(s, "objects"));
        let pts: Vec<Node> = pts_node
            .map(|o| o.children().filter(|c| c.is_element()).collect())
            .unwrap_or_default();
        let bodies_on: Vec<String> = pts
            .iter()
            .map(|p| last(text(*p, "socket_parent_frame").unwrap_or("")).to_string())
            .collect();
        let on_foot = bodies_on
            .iter()
            .any(|b| matches!(b.as_str(), "talus_r" | "calcn_r" | "toes_r"));
        let frames: std::collections::BTreeSet<Option<&str>> =
            bodies_on.iter().map(|b| frame_of(b)).collect();
        if !on_foot || frames.len() < 2 {
            report.not_crossing.push(fname);
            continue;
        }
        if !MUSCLE_CLASSES.contains(&class) {
            report.unsupported.push(Unsupported {
                name: fname,
                kind: class.to_string(),
                why: "crosses the ankle complex, but only Thelen2003Muscle and \
                      Millard2012EquilibriumMuscle are imported; left out"
                    .into(),
            });
            continue;
        }
        if let Some(b) = bodies_on.iter().find(|b| frame_of(b).is_none()) {
            report.unsupported.push(Unsupported {
                name: fname,
                kind: class.to_string(),
                why: format!(
                    "has a path point on body {b}, which this model does not carry (tibia, \
                     femur via the knee, talus, calcaneus, toes only); left out"
                ),
            });
            continue;
        }
        // Wrap objects.
        let wraps: Vec<String> = child(gp, "PathWrapSet")
            .and_then(|s| child(s, "objects"))
            .map(|o| {
                o.children()
                    .filter(|c| c.is_element())
                    .map(|w| text(w, "wrap_object").unwrap_or("?").to_string())
                    .collect()
            })
            .unwrap_or_default();
        for w in &wraps {
            report.unsupported.push(Unsupported {
                name: format!("{fname}/{w}"),
                kind: "PathWrap".into(),
                why: "wrap objects are not modelled: the path is the straight polyline \
                      through its points"
                    .into(),
            });
        }
        let mut path = Vec::new();
        for p in &pts {
            if let Some(point) = path_point(*p, &fname, at, report)? {
                path.push(point);
            }
        }
        let spec = muscle_spec(f, class, &fname, path, report)?;
        report.muscles.push(fname);
        muscles.push(spec);
    }
    Ok(muscles)
}
