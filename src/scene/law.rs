//! The law a scene names: [`Law`], turned into a typed run's laws by [`Scene::laws`] through
//! [`SceneLaw`], and the time-step advice for it.

use super::{ModelKind, Scene};
use crate::Error;
use crate::contact::{CundallStrackLuding, HertzCoefficient, LiggghtsHertzHistory, ThesisContact};
use crate::stability::{self, TimeStepAdvice};

/// The law a scene runs with, monomorphised once at the start of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Law {
    /// The thesis model.
    Thesis(ThesisContact),
    /// LIGGGHTS `hertz tangential history`.
    Liggghts(LiggghtsHertzHistory),
}

/// A law a scene can name: taken out of the scene's [`Law`] by [`SceneLaw::of`], tagged in
/// checkpoints by [`SceneLaw::TAG`]. Every driver builds its run through [`crate::run::Run::new`],
/// which takes the law from the scene, and a restored run takes it from its scene text again, so
/// the law never travels apart from the keys that define it. Its [`Default`] is only a
/// placeholder for deserialising, replaced at once.
pub trait SceneLaw: crate::contact::ContactLaw + Default {
    /// The checkpoint header's law byte.
    const TAG: u8;
    /// This law, if the scene's law is one.
    fn of(law: Law) -> Option<Self>;
}

impl SceneLaw for ThesisContact {
    const TAG: u8 = 0;
    fn of(law: Law) -> Option<Self> {
        match law {
            Law::Thesis(l) => Some(l),
            Law::Liggghts(_) => None,
        }
    }
}

impl SceneLaw for LiggghtsHertzHistory {
    const TAG: u8 = 1;
    fn of(law: Law) -> Option<Self> {
        match law {
            Law::Liggghts(l) => Some(l),
            Law::Thesis(_) => None,
        }
    }
}

impl Scene {
    /// The grain-grain and the grain-wall law of this scene, as a `L`; an error naming
    /// `model.kind` if the scene's law is another.
    pub fn laws<L: SceneLaw>(&self) -> Result<(L, L), Error> {
        let law = L::of(self.law()).ok_or_else(|| {
            Error::invalid("model.kind", format!("{:?}", self.model.kind), "the law this run was built for")
        })?;
        let (mu_static, mu_dynamic) = self.wall_friction();
        Ok((law, law.with_friction(mu_static, mu_dynamic)))
    }

    /// The contact law.
    pub fn law(&self) -> Law {
        let m = &self.model;
        match m.kind {
            ModelKind::Thesis => Law::Thesis(ThesisContact {
                e: HertzCoefficient(m.e),
                damping: m.damping,
                tangential: CundallStrackLuding {
                    mu_static: m.mu_static,
                    mu_dynamic: m.mu_dynamic,
                    stiffness: m.k_t,
                    damping: m.gamma_t,
                    slip: m.slip_rule,
                    rotation: m.spring_rotation,
                    reference: m.spring,
                },
            }),
            ModelKind::Liggghts => Law::Liggghts(LiggghtsHertzHistory {
                limit_force: m.limit_force,
                ..LiggghtsHertzHistory::from_material(m.young, m.poisson, m.restitution, m.friction)
            }),
        }
    }

    /// Friction coefficients (static, dynamic) of the grain-wall contacts: the wall keys, or the
    /// grains' values where unset (a law with one coefficient uses the first).
    pub fn wall_friction(&self) -> (f64, f64) {
        let m = &self.model;
        match m.kind {
            ModelKind::Thesis => (m.wall_mu_static.unwrap_or(m.mu_static), m.wall_mu_dynamic.unwrap_or(m.mu_dynamic)),
            ModelKind::Liggghts => {
                let mu = m.wall_friction.unwrap_or(m.friction);
                (mu, mu)
            }
        }
    }

    /// The time-step advice for this scene's law, grains, walls and integrator.
    pub fn advice(&self) -> Result<TimeStepAdvice, Error> {
        let args = (self.min_radius(), self.grains.density, self.integration.impact_speed, Some(self.edge_radius()));
        let integrator = self.integrator();
        match self.law() {
            Law::Thesis(l) => stability::advise(&l, args.0, args.1, args.2, args.3, &integrator),
            Law::Liggghts(l) => stability::advise(&l, args.0, args.1, args.2, args.3, &integrator),
        }
    }

    /// The time step the run uses (s): the one given, or the advised one.
    pub fn time_step(&self) -> Result<f64, Error> {
        match self.integration.dt {
            Some(dt) => Ok(dt),
            None => Ok(self.advice()?.advised),
        }
    }
}
