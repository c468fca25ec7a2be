use rockdem::*;
struct Obs(std::time::Instant);
impl job::JobObserver for Obs {
    fn genesis(&mut self, s: specimen::GenesisStage) { eprintln!("{:.1}s {:?}", self.0.elapsed().as_secs_f64(), s); }
    fn test(&mut self, p: loading::Progress) -> loading::Control {
        if p.row.step % 5000 == 0 { eprintln!("{:.1}s step {} strain {:.5} stress {:.2} MPa top {:.2} bot {:.2} cracks {}/{} ke/se {:.2e}", self.0.elapsed().as_secs_f64(), p.row.step, p.row.strain_axial, p.row.stress/1e6, p.row.stress_top/1e6, p.row.stress_bottom/1e6, p.row.cracks_tensile, p.row.cracks_shear, p.row.kinetic_energy/p.row.strain_energy.max(1e-30)); }
        loading::Control::Continue
    }
}
fn main() {
    let path = std::env::args().nth(1).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let scene = scene::Scene::from_ron_str(&text, &path).unwrap();
    let out = job::run(&scene, &mut Obs(std::time::Instant::now())).unwrap();
    let s = &out.specimen;
    eprintln!("particles {} bonds {} porosity {:.4} w {:.5} h {:.5} floaters {} genesis steps {} dt {:.3e} crit {:.3e}", s.model.particles.len(), s.bonds, s.porosity, s.width, s.height, s.floaters_removed, s.genesis_steps, out.dt, out.critical_dt);
    let r = &out.results;
    eprintln!("UCS {:.2} MPa E {:.2} GPa (sec {:.2}) nu {:.3} CIS {:?} CDS {:?} cracks t {} s {} peak strain {:.5} AE {:?}/{:?} imb {:.3} ke {:.2e}", r.ucs/1e6, r.young_tangent/1e9, r.young_secant/1e9, r.poisson, r.cis.map(|x|x/1e6), r.cds.map(|x|x/1e6), r.cracks_tensile, r.cracks_shear, r.peak_strain, r.ae_peak_stress_pre_peak.map(|x|x/1e6), r.ae_peak_stress_overall.map(|x|x/1e6), r.platen_imbalance_max, r.energy_ratio_max);
    eprintln!("genesis {:.1}s test {:.1}s steps {} pss {:.3e} warnings {:?}", out.genesis_s, out.test_s, out.record.steps, out.particle_steps_per_s, out.warnings);
}
