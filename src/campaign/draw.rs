//! The campaign's distributions: run `index` of campaign `seed` as a
//! scenario file's text (docs/campaign.md lists every distribution). The
//! draw depends on (seed, index) alone, so a run is the same scenario in
//! any shard, on any machine, and its TOML reproduces it with `pvi simulate`.

use crate::panda::Panda;
use crate::sim::run::start_pose;
use nalgebra::Vector3;
use pvi_stats::Rng;
use std::fmt::Write as _;

/// The region the start and end points are drawn from (m, base frame):
/// where the locked Panda reaches with its flange pointing down.
pub const WORKSPACE: [[f64; 2]; 3] = [[0.30, 0.62], [-0.35, 0.35], [0.20, 0.60]];

/// The shoulder's centre (m): the sphere of the arm's reach is centred there.
const SHOULDER: [f64; 3] = [0.0, 0.0, 0.333];

/// Share of runs whose reference ends beyond the arm's reach.
pub const NEAR_SINGULAR_SHARE: f64 = 0.1;

/// The random generator of run `index` of campaign `seed`.
fn rng_of(seed: u64, index: u64) -> Rng {
    Rng::new(seed ^ index.wrapping_mul(0x9E37_79B9_7F4A_7C15).rotate_left(17))
}

fn unit(rng: &mut Rng) -> Vector3<f64> {
    loop {
        let v = Vector3::new(rng.normal(), rng.normal(), rng.normal());
        if v.norm() > 1e-3 {
            return v.normalize();
        }
    }
}

/// A point of the workspace, to the 10 um the scenario file keeps (the
/// start is checked as the run will see it).
fn in_workspace(rng: &mut Rng) -> Vector3<f64> {
    Vector3::from_fn(|i, _| (rng.range(WORKSPACE[i][0], WORKSPACE[i][1]) * 1e5).round() / 1e5)
}

fn clamp_to_workspace(p: Vector3<f64>) -> Vector3<f64> {
    Vector3::from_fn(|i, _| p[i].clamp(WORKSPACE[i][0], WORKSPACE[i][1]))
}

/// The flange can be placed at `p` pointing down (the controller's start).
fn reachable(model: &Panda<6>, p: &Vector3<f64>) -> bool {
    start_pose(model, p).is_ok()
}

fn list(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| format!("{x:.5}")).collect();
    format!("[{}]", items.join(", "))
}

/// Run `index` of campaign `seed` as scenario TOML (id `campaign-<seed>-<index>`).
pub fn scenario_text(seed: u64, index: u64) -> String {
    let mut rng = rng_of(seed, index);
    let model = Panda::locked();
    let mut start = in_workspace(&mut rng);
    while !reachable(&model, &start) {
        start = in_workspace(&mut rng);
    }
    let near_singular = rng.chance(NEAR_SINGULAR_SHARE);
    let end = if near_singular {
        // beyond reach: 0.85-1.0 m from the shoulder, the arm stretches out
        let shoulder = Vector3::from(SHOULDER);
        let out = (start - shoulder).normalize();
        shoulder + out * rng.range(0.85, 1.0)
    } else {
        // a move of 0.1-0.5 m inside the workspace
        loop {
            let end = clamp_to_workspace(start + unit(&mut rng) * rng.range(0.1, 0.5));
            if (end - start).norm() >= 0.1 {
                break end;
            }
        }
    };
    let ramp = rng.range(3.0, 8.0);
    let duration = ramp + 1.5;
    let mut text = String::new();
    let _ = writeln!(
        text,
        "# pvi campaign --seed {seed}: run {index} (docs/campaign.md), reproduced by `pvi simulate` on this file"
    );
    let _ = writeln!(text, "id = \"campaign-{seed}-{index}\"");
    let _ = writeln!(
        text,
        "description = \"randomized run {index} of campaign {seed}{}\"",
        if near_singular {
            ", reference beyond reach"
        } else {
            ""
        }
    );
    text.push_str("robot = \"panda\"\ncontroller = \"pvi\"\n");
    let _ = writeln!(text, "duration = {duration:.3}");
    text.push_str("control_period = 0.001\nprediction_step = 0.1\n");
    let _ = writeln!(text, "gamma = {:.3}", rng.range(1.0, 6.0));
    let predictor = if rng.chance(0.8) {
        "linear"
    } else {
        "constant"
    };
    let _ = writeln!(text, "predictor = \"{predictor}\"");
    let _ = writeln!(text, "stiffness = {:.1}", rng.range(100.0, 300.0));
    text.push_str("rotational_stiffness = 10.0\n");
    sensors_and_plant(&mut rng, duration, &mut text);
    let _ = writeln!(
        text,
        "\n[reference]\nwaypoints = [[0.0, {:.5}, {:.5}, {:.5}], [{ramp:.3}, {:.5}, {:.5}, {:.5}]]",
        start.x, start.y, start.z, end.x, end.y, end.z
    );
    let obstacles = obstacles(&mut rng, &start, &end, duration, &mut text);
    push(&mut rng, &start, &obstacles, ramp, &mut text);
    text
}

/// Sensor noise, force dropout and plant mismatch (top-level keys and `[faults]`).
fn sensors_and_plant(rng: &mut Rng, duration: f64, text: &mut String) {
    let force_noise = if rng.chance(0.5) {
        rng.range(0.1, 1.0)
    } else {
        0.0
    };
    let dropout = rng.chance(0.15).then(|| {
        let from = rng.range(0.5, duration - 1.0);
        [from, from + rng.range(0.2, 1.5)]
    });
    // a frozen reading is only detectable against noise
    let force_noise = if dropout.is_some() {
        force_noise.max(0.1)
    } else {
        force_noise
    };
    let _ = writeln!(text, "force_noise = {force_noise:.3}");
    let _ = writeln!(text, "seed = {}", rng.next_u64() >> 12);
    if rng.chance(0.3) {
        text.push_str("inertials = \"alternative\"\n");
    }
    let friction = *rng.pick(&["none", "none", "smooth", "sticking"]);
    let _ = writeln!(text, "plant_friction = \"{friction}\"");
    if rng.chance(0.3) {
        let _ = writeln!(text, "plant_torque_lag = {:.4}", rng.range(0.001, 0.005));
    }
    let joint_noise = rng.chance(0.3);
    if joint_noise || dropout.is_some() {
        text.push_str("\n[faults]\n");
    }
    if joint_noise {
        let _ = writeln!(text, "joint_noise = {:.2e}", rng.range(0.0, 2e-4));
        let _ = writeln!(text, "joint_velocity_noise = {:.2e}", rng.range(0.0, 5e-3));
    }
    if let Some([a, b]) = dropout {
        let _ = writeln!(
            text,
            "force_dropout = [{a:.3}, {b:.3}]\nstale_force_ticks = 20"
        );
    }
}

/// 1-4 obstacles near the path, clear of the start; the centres at t = 0.
fn obstacles(
    rng: &mut Rng,
    start: &Vector3<f64>,
    end: &Vector3<f64>,
    duration: f64,
    text: &mut String,
) -> Vec<Vector3<f64>> {
    let count = 1 + rng.below(4);
    let path = end - start;
    let mut centres = Vec::new();
    while centres.len() < count {
        let radius = rng.range(0.03, 0.08);
        let moving = rng.chance(0.3);
        let velocity = if moving {
            unit(rng) * rng.range(0.01, 0.05)
        } else {
            Vector3::zeros()
        };
        // a point of the path, moved off it by up to the radius plus 3 cm
        let placed = (0..20).find_map(|_| {
            let on_path = start + path * rng.range(0.25, 0.9);
            let mut side = unit(rng);
            side -= path * (side.dot(&path) / path.norm_squared().max(1e-12));
            let side = side.try_normalize(1e-9).unwrap_or_else(Vector3::x);
            let centre = on_path + side * rng.range(0.0, radius + 0.03);
            // moving ones start where their path at the run's middle crosses this point
            let centre = centre - velocity * (duration / 2.0);
            ((centre - start).norm() > radius + 0.03).then_some(centre)
        });
        let Some(centre) = placed else { continue };
        let _ = writeln!(
            text,
            "\n[[obstacles]]\ncentre = {}\nradius = {radius:.4}",
            list(centre.as_slice())
        );
        if moving {
            let _ = writeln!(text, "velocity = {}", list(velocity.as_slice()));
        }
        centres.push(centre);
    }
    centres
}

/// The operator's push (70 % of runs): toward an obstacle or anywhere.
fn push(
    rng: &mut Rng,
    start: &Vector3<f64>,
    obstacles: &[Vector3<f64>],
    ramp: f64,
    text: &mut String,
) {
    if !rng.chance(0.7) {
        return;
    }
    let toward = obstacles.first().filter(|_| rng.chance(0.5));
    let direction = match toward {
        Some(c) => (c - start).try_normalize(1e-9).unwrap_or_else(|| unit(rng)),
        None => unit(rng),
    };
    let amplitude = rng.range(5.0, 30.0);
    let start_time = rng.range(0.5, ramp);
    let _ = write!(
        text,
        "\n[push]\namplitude = {amplitude:.2}\ndirection = {}\nstart = {start_time:.3}\n",
        list(direction.as_slice())
    );
    if rng.chance(0.5) {
        let _ = writeln!(
            text,
            "profile = \"half_sine\"\nduration = {:.3}",
            rng.range(0.5, 3.0)
        );
    } else {
        let _ = writeln!(
            text,
            "profile = \"ramp_hold\"\nramp = {:.3}\nduration = {:.3}\nrelease = {:.3}",
            rng.range(0.3, 1.5),
            rng.range(1.5, 4.0),
            rng.range(0.0, 1.0)
        );
    }
}

#[cfg(test)]
mod tests {
    use super::scenario_text;
    use crate::sim::Scenario;

    #[test]
    fn every_draw_is_a_valid_scenario_and_depends_on_seed_and_index_alone() {
        for index in 0..40 {
            let text = scenario_text(7, index);
            let s = Scenario::parse(&text, "draw").unwrap_or_else(|e| panic!("{e}\n{text}"));
            assert!((1..=4).contains(&s.obstacles.len()), "{text}");
            assert_eq!(text, scenario_text(7, index));
        }
        assert_ne!(scenario_text(7, 0), scenario_text(8, 0));
    }
}
