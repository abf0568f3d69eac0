//! Checkpoints of a process: its serialized form (parameters, configuration, wall and
//! noise rules, generator state and counters), checked on the way in, and the JSON and
//! file helpers.

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use super::{
    Clock, Config, ConfigurationChain, Drawing, Error, Lattice, NoiseRule, Params, Phase,
    Propagator, SparseLattice, Stepping, StickSlipProcess, WallRule,
};
use rand::Rng;
use rand_distr::Distribution;

use super::DefaultRng;
use crate::coefficients::UniformQ;
use crate::lattice::{Known, KnownRef};
use crate::wall::AnchoringWall;

#[derive(Serialize)]
struct ProcessRef<'a, R, D, W, N> {
    params: &'a Params,
    lattice: &'a Lattice<D>,
    wall: &'a W,
    /// The noise rule (`null` for the paper's).
    noise: &'a N,
    rng: &'a R,
    #[serde(flatten)]
    clock: &'a Clock,
    drawing: Drawing,
    stepping: Stepping,
    /// With sparse stepping: the rows known whole, the list of single known numbers
    /// in its order with their values, and the generator outputs buffered for
    /// single draws.
    #[serde(skip_serializing_if = "Option::is_none")]
    known: Option<KnownRef<'a>>,
}

#[derive(Deserialize)]
#[serde(bound(
    deserialize = "R: Deserialize<'de>, D: Deserialize<'de> + Distribution<f64>, W: Deserialize<'de>, N: Deserialize<'de>"
))]
struct ProcessRepr<R, D, W, N> {
    params: Params,
    lattice: Lattice<D>,
    wall: W,
    /// Checkpoints from before noise rules have none: the paper's rule.
    #[serde(default)]
    noise: Option<N>,
    rng: R,
    #[serde(flatten)]
    clock: Clock,
    #[serde(default)]
    drawing: Drawing,
    /// Checkpoints from before sparse stepping are dense.
    #[serde(default = "dense")]
    stepping: Stepping,
    #[serde(default)]
    known: Option<Known>,
}

fn dense() -> Stepping {
    Stepping::Dense
}

/// Every invariant of the state that the steps keep (the type's `# Model`): the
/// lattice has the parameters' geometry; `k <= t` (a stick raises both, a slip
/// lowers `k`); the last return is at most `t`, and is `t` when `k = 0` (only a slip
/// to zero brings `k` there); inside a slip event (`slip_height > 0`) the force index
/// before it is `k + slip_height`, `k > 0` and the last tested step slipped; outside
/// one, a last tested stick leaves `k >= 2`; an untested last step (`None`) leaves
/// `k = 1`, or nothing has happened (`k = t = 0`); `k dF` and `t dt` are finite.
fn check_counters<R, D, W, N>(r: &ProcessRepr<R, D, W, N>) -> Result<(), Error> {
    let corrupt = |message: String| Error::corrupt("process checkpoint", message);
    let (lp, hp) = (r.params.half_width(), r.params.height());
    let (ll, hl) = (r.lattice.half_width(), r.lattice.height());
    if (ll, hl) != (lp, hp) {
        return Err(corrupt(format!(
            "the lattice is L = {ll}, H = {hl} but the parameters say L = {lp}, H = {hp}"
        )));
    }
    let (k, t) = (r.clock.k, r.clock.t);
    if k > t {
        return Err(corrupt(format!(
            "force index k = {k} above the time index t = {t} (every run has k <= t)"
        )));
    }
    if r.clock.last_return > t {
        return Err(corrupt(format!(
            "last return at t = {} after the time index t = {t}",
            r.clock.last_return
        )));
    }
    if k == 0 && t > 0 && r.clock.last_return != t {
        return Err(corrupt(format!(
            "k = 0 at t = {t} but the last return is at t = {} (k reaches 0 only by a return)",
            r.clock.last_return
        )));
    }
    if r.clock.slip_k_before > t {
        return Err(corrupt(format!(
            "force index before the slip event {} above t = {t}",
            r.clock.slip_k_before
        )));
    }
    if r.clock.slip_height > 0 {
        if k == 0 || r.clock.slip_k_before != k.saturating_add(r.clock.slip_height) {
            return Err(corrupt(format!(
                "slip event of height {} from k = {} does not end at the current k = {k} > 0",
                r.clock.slip_height, r.clock.slip_k_before
            )));
        }
        if r.clock.last_tested != Some(Phase::Slip) {
            return Err(corrupt(format!(
                "inside a slip event of height {} but the last tested step is {:?}",
                r.clock.slip_height, r.clock.last_tested
            )));
        }
    }
    let consistent = match r.clock.last_tested {
        None => (k == 0 && t == 0) || (k == 1 && r.clock.slip_height == 0),
        Some(Phase::Stick) => k >= 2 && r.clock.slip_height == 0,
        Some(Phase::Slip) => r.clock.slip_height > 0 || k == 0,
    };
    if !consistent {
        return Err(corrupt(format!(
            "last tested step {:?} with k = {k}, t = {t} and a slip event of height {}: no run reaches this",
            r.clock.last_tested, r.clock.slip_height
        )));
    }
    Ok(())
}

impl<R: Serialize, D: Serialize, W: WallRule + Serialize, N: Serialize> Serialize
    for StickSlipProcess<D, W, R, N>
{
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let chain = &self.chain;
        ProcessRef {
            params: &chain.params,
            lattice: chain.config.lattice(),
            wall: chain.propagator.wall(),
            noise: &chain.noise,
            rng: &chain.rng,
            clock: &self.clock,
            drawing: chain.drawing,
            stepping: chain.stepping(),
            known: chain.sparse_lattice().map(SparseLattice::known),
        }
        .serialize(serializer)
    }
}

/// A generator whose next outputs are all equal is stuck (an all-zero Xoshiro
/// state, say): every "random" number would be the same, and a process would run
/// on frozen numbers. The crate checks its own generator's state fully when it is
/// read ([`DefaultRng`]); for another crate's generator this is the check it can
/// make cheaply, on a copy, before the process uses it. It cannot see subtler
/// broken states (a state that cycles quickly, say): those are the generator's
/// own to refuse.
fn check_generator<R: rand::Rng + Clone>(rng: &R) -> Result<(), Error> {
    let mut probe = rng.clone();
    let first = probe.next_u64();
    if (0..3).all(|_| probe.next_u64() == first) {
        return Err(Error::corrupt(
            "process checkpoint",
            format!(
                "the generator's next four outputs are all {first:#x}: its state is \
                 stuck (an all-zero state?), so every number drawn would be the same"
            ),
        ));
    }
    Ok(())
}

impl<'de, R, D, W, N> Deserialize<'de> for StickSlipProcess<D, W, R, N>
where
    R: Deserialize<'de> + rand::Rng + Clone,
    D: Deserialize<'de> + Distribution<f64>,
    W: Deserialize<'de> + WallRule,
    N: Deserialize<'de> + NoiseRule,
{
    fn deserialize<De: Deserializer<'de>>(deserializer: De) -> Result<Self, De::Error> {
        let r = ProcessRepr::<R, D, W, N>::deserialize(deserializer)?;
        let bad = |e: Error| serde::de::Error::custom(e);
        check_counters(&r).map_err(bad)?;
        check_generator(&r.rng).map_err(bad)?;
        // No rule saved (a checkpoint from before noise rules, or the paper's rule
        // written as `null`): a rule that is a unit value (the paper's) reads from
        // nothing; any other is missing.
        let noise = match r.noise {
            Some(noise) => noise,
            None => N::deserialize(serde::de::value::UnitDeserializer::<De::Error>::new())
                .map_err(|_| {
                    bad(Error::corrupt(
                        "process checkpoint",
                        "no noise rule saved, and the process's rule is not the paper's",
                    ))
                })?,
        };
        noise.check(&r.params).map_err(bad)?;
        if r.stepping == Stepping::Sparse && noise.uniform(&r.params).is_none() {
            return Err(bad(Error::SparseNoise { rule: noise.name() }));
        }
        let propagator = Propagator::with_wall(&r.params, r.wall);
        let config = match (r.stepping, r.known) {
            (Stepping::Dense, None) => Config::Dense(r.lattice),
            (Stepping::Sparse, Some(k)) => Config::Sparse(Box::new(
                SparseLattice::from_known(r.lattice, k).map_err(bad)?,
            )),
            (stepping, known) => {
                return Err(bad(Error::corrupt(
                    "process checkpoint",
                    format!(
                        "{stepping:?} stepping {} a list of known numbers",
                        if known.is_some() { "with" } else { "without" }
                    ),
                )));
            }
        };
        Ok(StickSlipProcess {
            chain: ConfigurationChain {
                params: r.params,
                config,
                propagator,
                rng: r.rng,
                drawing: r.drawing,
                noise,
                noise_scratch: crate::noise::Scratch::default(),
                relative: Vec::new(),
                share: crate::stats::Regenerative::new(),
                share_open: (0.0, 0),
                share_range: (f64::INFINITY, f64::NEG_INFINITY),
            },
            clock: r.clock,
        })
    }
}

/// Checkpoint helpers: JSON strings and files, with the crate's own errors (see
/// [`checkpoint`](crate::checkpoint)).
impl<R, D, W, N> StickSlipProcess<D, W, R, N>
where
    R: serde::Serialize + serde::de::DeserializeOwned + Rng + Clone,
    D: serde::Serialize + serde::de::DeserializeOwned + rand_distr::Distribution<f64>,
    W: serde::Serialize + serde::de::DeserializeOwned + WallRule,
    N: serde::Serialize + serde::de::DeserializeOwned + NoiseRule,
{
    /// The process as a JSON checkpoint: parameters, configuration, wall rule,
    /// generator state and counters.
    ///
    /// ```
    /// use arching::{Params, StickSlipProcess};
    ///
    /// let mut process = StickSlipProcess::new(Params::builder().with_half_width(8).build()?, 1)?;
    /// process.run_steps(100, &mut ())?;
    /// let saved = process.to_checkpoint()?;
    /// let mut resumed = StickSlipProcess::from_checkpoint(&saved)?;
    /// process.run_steps(100, &mut ())?;
    /// resumed.run_steps(100, &mut ())?;
    /// assert_eq!((resumed.k(), resumed.t()), (process.k(), process.t()));
    /// # Ok::<(), arching::Error>(())
    /// ```
    ///
    /// # Errors
    ///
    /// [`Error::Checkpoint`] if a part refuses to serialize.
    pub fn to_checkpoint(&self) -> crate::error::Result<String> {
        crate::checkpoint::to_json(self)
    }

    /// Writes the checkpoint to `path` (atomically: a temporary file, then a rename).
    ///
    /// # Errors
    ///
    /// [`Error::Io`] naming the file; [`Error::Checkpoint`].
    pub fn save(&self, path: impl AsRef<std::path::Path>) -> crate::error::Result<()> {
        crate::checkpoint::save(self, path)
    }
}

/// Reading checkpoints back: for the paper's process (the default type parameters),
/// so that `StickSlipProcess::from_checkpoint(..)` needs no type annotation. A process
/// with other rules reads back with [`checkpoint::from_json`](crate::checkpoint::from_json)
/// or [`checkpoint::load`](crate::checkpoint::load) and its type named, e.g.
/// `checkpoint::load::<StickSlipProcess<ConstantQ, FrictionWall>>(path)`.
impl StickSlipProcess<UniformQ, AnchoringWall, DefaultRng> {
    /// The process saved by [`to_checkpoint`](Self::to_checkpoint), validated; it
    /// continues exactly where the saved one stopped.
    ///
    /// # Errors
    ///
    /// [`Error::Checkpoint`] for malformed JSON or invalid contents.
    pub fn from_checkpoint(json: &str) -> crate::error::Result<Self> {
        crate::checkpoint::from_json(json)
    }

    /// Reads a checkpoint written by [`save`](Self::save).
    ///
    /// # Errors
    ///
    /// [`Error::Io`] naming the file; [`Error::Checkpoint`].
    pub fn load(path: impl AsRef<std::path::Path>) -> crate::error::Result<Self> {
        crate::checkpoint::load(path)
    }
}
