//! `rockdem dfn`: a fracture network generated and checked against its statistics.

use super::*;
use anyhow::Result;
use rockdem::io::output::Staging;
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct DfnCommand {
    pub scene: PathBuf,
    #[arg(long)]
    pub out: PathBuf,
}

impl DfnCommand {
    pub fn run(&self) -> Result<()> {
        cmd_dfn(&self.scene, &self.out)
    }
}

fn cmd_dfn(path: &Path, dir: &Path) -> Result<()> {
    use rand::SeedableRng;
    let scene = load_scene(path)?;
    let Some(spec) = scene.dfn.clone() else {
        return Err(InputError::NoDfn(path.display().to_string()).into());
    };
    let domain = glam::DVec2::new(spec.domain_m.0, spec.domain_m.1);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(rockdem::scene::DfnSpec::seed(scene.seed));
    let net = rockdem::lab_test::dfn::generate(&spec.sets, glam::DVec2::ZERO, domain, &mut rng);
    let stats = rockdem::lab_test::dfn::statistics(&net, &spec.sets, spec.scan_lines);
    let traces = net.traces_in(net.lo, net.hi);
    let staging = Staging::new(dir)?;
    let mut w = csv::Writer::from_path(staging.path("dfn.csv"))?;
    w.write_record([
        "set", "x1", "y1", "x2", "y2", "dip_deg", "length_m", "throw_m",
    ])?;
    for (j, k) in &traces {
        let f = &net.fractures[*k];
        w.write_record([
            (j.set + 1).to_string(),
            format!("{:.6}", j.a.x),
            format!("{:.6}", j.a.y),
            format!("{:.6}", j.b.x),
            format!("{:.6}", j.b.y),
            format!("{:.4}", f.dip_deg),
            format!("{:.6}", (j.b - j.a).length()),
            format!("{:.6}", f.throw),
        ])?;
    }
    w.flush()?;
    let mut w = csv::Writer::from_path(staging.path("dfn_summary.csv"))?;
    for s in &stats {
        w.serialize(s)?;
    }
    w.flush()?;
    #[cfg(feature = "plots")]
    {
        let joints: Vec<rockdem::dem::joints::Joint> = traces.iter().map(|(j, _)| *j).collect();
        rockdem::io::plot::dfn_png(
            &staging.path("dfn.png"),
            &format!(
                "{}: {} traces in {} × {} m",
                scene.name,
                joints.len(),
                domain.x,
                domain.y
            ),
            &joints,
            net.lo,
            net.hi,
            spec.sets.len(),
        )?;
        let inside = |f: &&rockdem::lab_test::dfn::Fracture| {
            f.centre.x >= 0.0
                && f.centre.y >= 0.0
                && f.centre.x <= domain.x
                && f.centre.y <= domain.y
        };
        let per_set = |get: fn(&rockdem::lab_test::dfn::Fracture) -> f64| -> Vec<Vec<f64>> {
            (0..spec.sets.len())
                .map(|k| {
                    net.fractures
                        .iter()
                        .filter(|f| f.set as usize == k)
                        .filter(inside)
                        .map(get)
                        .collect()
                })
                .collect()
        };
        rockdem::io::plot::dfn_statistics_png(
            &staging.path("dfn_statistics.png"),
            &format!("{}: fracture sets", scene.name),
            &per_set(|f| f.dip_deg),
            &per_set(|f| f.length),
        )?;
    }
    let written = staging.commit()?;
    println!("set  count   P10 (asked)     P21   dip mean/sd (asked)        length mean/sd (asked)    spacing mean/sd (asked)");
    for s in &stats {
        println!(
            "{:>3} {:>6} {:>5.2} ({:>4.2}) {:>7.2}   {:>6.2}/{:<5.2} ({:.2}/{:.2})   {:>5.2}/{:<4.2} ({:.2}/{:.2})   {:>5.2}/{:<4.2} ({:.2}/{:.2})",
            s.set + 1,
            s.count,
            s.p10,
            s.requested_density_per_m,
            s.p21,
            s.dip_mean_deg,
            s.dip_sd_deg,
            s.requested_dip_mean_deg,
            s.requested_dip_sd_deg,
            s.length_mean_m,
            s.length_sd_m,
            s.requested_length_mean_m,
            s.requested_length_sd_m,
            s.spacing_mean_m,
            s.spacing_sd_m,
            s.requested_spacing_mean_m,
            s.requested_spacing_sd_m
        );
    }
    println!("results in {}", written.display());
    Ok(())
}
