//! The configuration seam: what the chain asks of the configuration it tests and
//! redraws ([`Store`]), with the two ways of keeping it, every number drawn
//! ([`Lattice`]) or each drawn when first read ([`SparseLattice`]), and the chain's
//! choice between them ([`Config`]).

use rand::Rng;

use super::Stepping;
use crate::coefficients::QLaw;
use crate::error::Result;
use crate::lattice::{Drawing, Lattice, SparseLattice};
use crate::propagator::{LoadField, Propagator};
use crate::wall::WallRule;

/// How a chain keeps the configuration it tests ([docs/MODEL.md section 4](crate::model),
/// rule 1) and redraws (rules 2 and 3). The chain's rules are written once against this;
/// a new way of keeping the numbers adds an implementation and a variant of [`Config`]
/// (one arm of `each_store!`), not a branch at every use.
pub(crate) trait Store<D> {
    /// The stepping this is.
    fn stepping(&self) -> Stepping;

    /// The lattice (with sparse stepping, its storage: see
    /// [`StickSlipProcess::lattice`](super::StickSlipProcess::lattice)).
    fn lattice(&self) -> &Lattice<D>;

    /// Whether the configuration transmits at `F > 0`, drawing what propagation reads
    /// and is not drawn yet from `rng`.
    fn transmits<W: WallRule, R: Rng>(
        &mut self,
        propagator: &mut Propagator<W>,
        drawing: Drawing,
        rng: &mut R,
    ) -> Result<bool>
    where
        D: QLaw;

    /// The redraw after a stick: each number with probability `p` (rule 2).
    fn after_stick<R: Rng>(&mut self, p: f64, rng: &mut R) -> Result<()>
    where
        D: QLaw;

    /// The redraw after a slip: every number (rule 3), as `drawing` says.
    fn after_slip<R: Rng>(&mut self, drawing: Drawing, rng: &mut R) -> Result<()>
    where
        D: QLaw;

    /// The load field under `force` of the configuration the next step tests, without
    /// changing it: what is not drawn yet is drawn on copies, with a copy of `rng`.
    fn field<W: WallRule, R: Rng + Clone>(
        &self,
        propagator: &mut Propagator<W>,
        force: f64,
        rng: &R,
    ) -> Result<LoadField>
    where
        D: QLaw + Clone;
}

impl<D> Store<D> for Lattice<D> {
    fn stepping(&self) -> Stepping {
        Stepping::Dense
    }

    fn lattice(&self) -> &Lattice<D> {
        self
    }

    fn transmits<W: WallRule, R: Rng>(
        &mut self,
        propagator: &mut Propagator<W>,
        drawing: Drawing,
        rng: &mut R,
    ) -> Result<bool>
    where
        D: QLaw,
    {
        propagator.transmits_with(self, drawing, rng)
    }

    fn after_stick<R: Rng>(&mut self, p: f64, rng: &mut R) -> Result<()>
    where
        D: QLaw,
    {
        Lattice::redraw_fraction(self, p, rng)
    }

    fn after_slip<R: Rng>(&mut self, drawing: Drawing, rng: &mut R) -> Result<()>
    where
        D: QLaw,
    {
        self.redraw_all_with(drawing, rng)
    }

    fn field<W: WallRule, R: Rng + Clone>(
        &self,
        propagator: &mut Propagator<W>,
        force: f64,
        rng: &R,
    ) -> Result<LoadField>
    where
        D: QLaw + Clone,
    {
        if self.is_drawn() {
            return propagator.field(self, force);
        }
        let mut lattice = self.clone();
        lattice.draw_rows(lattice.rows(), &mut rng.clone())?;
        propagator.field(&lattice, force)
    }
}

impl<D> Store<D> for SparseLattice<D> {
    fn stepping(&self) -> Stepping {
        Stepping::Sparse
    }

    fn lattice(&self) -> &Lattice<D> {
        SparseLattice::lattice(self)
    }

    fn transmits<W: WallRule, R: Rng>(
        &mut self,
        propagator: &mut Propagator<W>,
        _drawing: Drawing,
        rng: &mut R,
    ) -> Result<bool>
    where
        D: QLaw,
    {
        propagator.transmits((self, rng))
    }

    fn after_stick<R: Rng>(&mut self, p: f64, rng: &mut R) -> Result<()>
    where
        D: QLaw,
    {
        self.forget_fraction(p, rng)
    }

    fn after_slip<R: Rng>(&mut self, _drawing: Drawing, _rng: &mut R) -> Result<()>
    where
        D: QLaw,
    {
        self.forget_all();
        Ok(())
    }

    fn field<W: WallRule, R: Rng + Clone>(
        &self,
        propagator: &mut Propagator<W>,
        force: f64,
        rng: &R,
    ) -> Result<LoadField>
    where
        D: QLaw + Clone,
    {
        propagator.field((&mut self.clone(), &mut rng.clone()), force)
    }
}

/// The configuration as the chain keeps it: dense or sparse, chosen when the chain is
/// made ([`Stepping::for_params`]) and changed by `with_stepping`.
#[derive(Debug, Clone)]
pub(crate) enum Config<D> {
    Dense(Lattice<D>),
    Sparse(Box<SparseLattice<D>>),
}

/// `$body` with `$c` bound to the configuration's [`Store`], dense or sparse.
macro_rules! each_store {
    ($config:expr, $c:ident => $body:expr) => {
        match $config {
            Config::Dense($c) => $body,
            Config::Sparse($c) => $body,
        }
    };
}
pub(super) use each_store;

impl<D> Config<D> {
    /// The first configuration of a chain that steps as `stepping` says: drawn from
    /// `rng` at once (dense), or every number unknown (sparse).
    pub(super) fn new<R: Rng>(
        params: &crate::Params,
        law: D,
        stepping: Stepping,
        rng: &mut R,
    ) -> Result<Self>
    where
        D: QLaw,
    {
        Ok(match stepping {
            Stepping::Dense => Config::Dense(Lattice::new(params, law, rng)?),
            Stepping::Sparse => Config::Sparse(Box::new(SparseLattice::unknown(params, law)?)),
        })
    }

    /// The same configuration kept as `stepping` says (the unknown numbers drawn from
    /// `rng` when it becomes dense).
    pub(super) fn into_stepping<R: Rng>(self, stepping: Stepping, rng: &mut R) -> Result<Self>
    where
        D: QLaw,
    {
        Ok(match (self, stepping) {
            (Config::Dense(l), Stepping::Sparse) => {
                Config::Sparse(Box::new(SparseLattice::from_lattice(l)))
            }
            (Config::Sparse(s), Stepping::Dense) => Config::Dense(s.into_lattice(rng)?),
            (config, _) => config,
        })
    }

    /// The stepping.
    pub(super) fn stepping(&self) -> Stepping {
        each_store!(self, c => c.stepping())
    }

    /// The lattice (see [`Store::lattice`]).
    pub(super) fn lattice(&self) -> &Lattice<D> {
        each_store!(self, c => c.lattice())
    }

    /// The sparse configuration, with sparse stepping.
    pub(super) fn sparse(&self) -> Option<&SparseLattice<D>> {
        match self {
            Config::Sparse(s) => Some(s),
            Config::Dense(_) => None,
        }
    }
}
