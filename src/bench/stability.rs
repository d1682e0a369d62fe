//! `sablier bench stability`: the largest stable time step of each law and integrator against
//! the advice, from head-on collisions at multiples of the advised step.

use super::*;

/// A contact model of the stability and accuracy sweeps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Model {
    /// The thesis law (E = 1e8 Pa, A = 0.01 s: over-damped).
    Thesis,
    /// LIGGGHTS `hertz tangential history`, Y = 1.485e8 Pa, ν = 0.1, e = 0.5.
    Liggghts,
    /// The thesis law made stiff: E = 1e9 Pa.
    StiffThesis,
}

impl Model {
    /// All three.
    pub const ALL: [Model; 3] = [Model::Thesis, Model::Liggghts, Model::StiffThesis];

    /// Name for the tables.
    pub fn name(self) -> &'static str {
        match self {
            Model::Thesis => "thesis (E 1e8 Pa, A 0.01 s)",
            Model::Liggghts => "LIGGGHTS hertz (Y 1.485e8 Pa, e 0.5)",
            Model::StiffThesis => "thesis stiff (E 1e9 Pa)",
        }
    }

    pub(super) fn scene(self, integrator: &str) -> Result<Scene, Error> {
        let mut sets = vec![format!("integration.integrator=\"{integrator}\"")];
        match self {
            Model::Thesis => {}
            Model::Liggghts => sets.extend([
                "model.kind=\"liggghts\"".to_string(),
                "model.young=1.485e8".into(),
                "model.poisson=0.1".into(),
                "model.restitution=0.5".into(),
                "model.friction=0.6".into(),
            ]),
            Model::StiffThesis => sets.push("model.e=1e9".into()),
        }
        Scene::default_small().with_overrides(&sets)
    }
}

/// A head-on grain-grain collision of two grains of the scene's mean radius at `speed` (m/s).
pub(super) fn collide(scene: &Scene, dt: f64, speed: f64) -> Result<sablier::testing::Collision, Error> {
    struct HeadOn<'a> {
        scene: &'a Scene,
        dt: f64,
        speed: f64,
        max: u64,
    }
    impl LawVisitor for HeadOn<'_> {
        type Output = Result<sablier::testing::Collision, Error>;
        fn visit<L: SceneLaw>(self) -> Self::Output {
            let s = self.scene;
            let (law, _) = s.laws::<L>()?;
            let r = s.grains.radius;
            head_on(law, r, Some(r), s.grains.density, self.speed, self.dt, s.integrator(), self.max)
        }
    }
    let max = (20.0 * 1e-3 / dt) as u64 + 1000;
    scene.model.visit(HeadOn { scene, dt, speed, max })
}

/// One row of the stability table.
#[derive(Clone, Debug, PartialEq)]
pub struct StabilityRow {
    /// Model.
    pub model: Model,
    /// Integrator name.
    pub integrator: &'static str,
    /// Impact speed (m/s).
    pub speed: f64,
    /// The advice's stability limit for this integrator at the nominal impact speed (s).
    pub predicted: f64,
    /// The advice's limit when told this impact speed (`integration.impact_speed`) (s).
    pub predicted_at_speed: f64,
    /// Largest swept dt (s) whose restitution is within 0.01 of the converged one (the rebound
    /// speed within 1 % of the impact speed).
    pub accurate_to: Option<f64>,
    /// Smallest swept dt (s) at which the collision fails (restitution > 1, NaN, no end).
    pub fails_at: Option<f64>,
}

/// Factors of the predicted limit swept by [`stability`].
pub const STABILITY_FACTORS: [f64; 12] = [0.1, 0.25, 0.5, 0.75, 0.9, 1.0, 1.1, 1.25, 1.5, 2.0, 3.0, 5.0];

/// For each model and integrator, head-on collisions at the scene's impact speed and at 10 times
/// it, with dt swept over [`STABILITY_FACTORS`] times the advice's limit: where the restitution
/// leaves 0.01 of its converged value (dt = limit/200) and where the collision fails.
pub fn stability() -> Result<Vec<StabilityRow>, Error> {
    let mut rows = Vec::new();
    for model in Model::ALL {
        for integrator in ["gear5", "verlet"] {
            let scene = model.scene(integrator)?;
            let advice = scene.advice()?;
            let limit = advice.limit;
            for speed in [scene.integration.impact_speed, 10.0 * scene.integration.impact_speed] {
                let mut told = scene.clone();
                told.integration.impact_speed = speed;
                let predicted_at_speed = told.advice()?.limit;
                let converged = collide(&scene, limit / 200.0, speed)?.restitution;
                let mut accurate_to = None;
                let mut fails_at = None;
                for f in STABILITY_FACTORS {
                    let dt = f * limit;
                    match collide(&scene, dt, speed) {
                        Ok(c) if c.restitution.is_finite() && c.restitution <= 1.0 => {
                            if (c.restitution - converged).abs() <= 0.01 && fails_at.is_none() {
                                accurate_to = Some(dt);
                            }
                        }
                        _ => {
                            fails_at.get_or_insert(dt);
                        }
                    }
                }
                rows.push(StabilityRow {
                    model,
                    integrator,
                    speed,
                    predicted: limit,
                    predicted_at_speed,
                    accurate_to,
                    fails_at,
                });
            }
        }
    }
    Ok(rows)
}
