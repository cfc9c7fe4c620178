//! The core of `quadnav.vector.QuadnavVectorEnv`: N independent episodes stepped in one call,
//! in parallel on rayon's pool with the GIL released.
//!
//! Each environment is the episode of the single environment (`episode.rs`): the same closed
//! loop, observation, reward and end, so a vector step is N single steps bit for bit. Only
//! η_min is computed where it decides a contact instead of every step (the observations,
//! rewards and ends do not read it otherwise), so `info` holds no `eta_min`.
//!
//! Autoreset (Gymnasium's `NEXT_STEP` mode): the step after an environment's episode ended
//! resets it, ignores its action and returns its first observation with reward 0 and both
//! flags false. With `replan`, every reset plans the scene again with a planner seed drawn
//! from that environment's own generator (ChaCha8, seeded at `reset(seed)` with `seed + i`).

use crate::episode::Episode;
use crate::errors::value_error;
use crate::flight::PyPlan;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use quadnav::experiment::{prepare, Prepared};
use quadnav::sim::FlightOptions;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::sync::Arc;

/// One environment of the vector: its episode, whether it resets at the next step, its
/// generator.
struct Slot {
    episode: Episode,
    pending_reset: bool,
    rng: ChaCha8Rng,
}

impl Slot {
    /// Resets the episode (planning again first with `replan`).
    fn reset(&mut self, base: &Arc<Prepared>, replan: bool) {
        if replan {
            let mut scene = base.scene.clone();
            scene.planner.seed = self.rng.random::<u64>() >> 11;
            if let Ok(p) = prepare(scene) {
                self.episode.set_prepared(Arc::new(p));
            }
        }
        self.episode.reset();
        self.pending_reset = false;
    }
}

/// What one step wrote for one environment: its results and its `info` entries, taken in the
/// parallel loop so that the arrays are built from this compact buffer, not from every slot.
#[derive(Clone, Copy, Default)]
struct Out {
    reward: f64,
    terminated: bool,
    truncated: bool,
    diverged: bool,
    reset: bool,
    t: f64,
    tracking_error: f64,
    contacts: i64,
    in_contact: bool,
}

impl Out {
    /// Fills in the `info` entries of `s` after its step or reset.
    fn with_info(mut self, s: &Slot) -> Self {
        let e = &s.episode;
        self.t = e.t();
        self.tracking_error = e.tracking_error();
        let c = e.stepper().map(|st| st.contacts());
        self.contacts = c.map_or(0, |c| c.contacts as i64);
        self.in_contact = c.is_some_and(|c| c.in_contact);
        self
    }
}

/// The Rust half of `quadnav.vector.QuadnavVectorEnv` (use that class).
#[pyclass(module = "quadnav._quadnav")]
pub struct VectorCore {
    slots: Vec<Slot>,
    base: Arc<Prepared>,
    replan: bool,
    obs_size: usize,
    outs: Vec<Out>,
}

/// A new `n × obs_size` observation array for the parallel loop to fill (row i is environment
/// i's observation, written straight into the array's data).
fn obs_array(py: Python<'_>, n: usize, obs_size: usize) -> Bound<'_, PyArray2<f32>> {
    PyArray2::<f32>::zeros(py, [n, obs_size], false)
}

impl VectorCore {
    /// Reads an `N × 3` action array (float32 or float64).
    fn actions(&self, actions: &Bound<'_, PyAny>) -> PyResult<Vec<[f64; 3]>> {
        let n = self.slots.len();
        let bad = || value_error(format!("the actions must be an array of shape ({n}, 3)"));
        let rows = |shape: &[usize]| shape == [n, 3];
        if let Ok(a) = actions.extract::<PyReadonlyArray2<'_, f32>>() {
            if !rows(a.shape()) {
                return Err(bad());
            }
            let v = a.as_array();
            return Ok((0..n)
                .map(|i| [v[[i, 0]] as f64, v[[i, 1]] as f64, v[[i, 2]] as f64])
                .collect());
        }
        if let Ok(a) = actions.extract::<PyReadonlyArray2<'_, f64>>() {
            if !rows(a.shape()) {
                return Err(bad());
            }
            let v = a.as_array();
            return Ok((0..n).map(|i| [v[[i, 0]], v[[i, 1]], v[[i, 2]]]).collect());
        }
        Err(bad())
    }
}

#[pymethods]
impl VectorCore {
    /// `num_envs` environments flying `plan` (see `EnvCore` for the other arguments).
    #[new]
    #[pyo3(signature = (plan, num_envs, a_max, n_obstacles, terminate_on_contact, w_tracking, w_contact, w_action, divergence_penalty, safety_filter = false, replan = false))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        plan: &PyPlan,
        num_envs: usize,
        a_max: f64,
        n_obstacles: &Bound<'_, PyAny>,
        terminate_on_contact: bool,
        w_tracking: f64,
        w_contact: f64,
        w_action: f64,
        divergence_penalty: f64,
        safety_filter: bool,
        replan: bool,
    ) -> PyResult<Self> {
        if num_envs == 0 {
            return Err(value_error("num_envs must be at least 1"));
        }
        let cfg = crate::env::config(
            a_max,
            n_obstacles,
            terminate_on_contact,
            w_tracking,
            w_contact,
            w_action,
            divergence_penalty,
            safety_filter,
        )?;
        let base = plan.prepared.clone();
        let slots: Vec<Slot> = (0..num_envs)
            .map(|i| Slot {
                episode: Episode::new(base.clone(), cfg, FlightOptions::contacts_only()),
                pending_reset: true,
                rng: ChaCha8Rng::seed_from_u64(i as u64),
            })
            .collect();
        let obs_size = slots[0].episode.obs_size();
        Ok(VectorCore {
            outs: vec![Out::default(); num_envs],
            slots,
            base,
            replan,
            obs_size,
        })
    }

    /// Number of environments.
    #[getter]
    fn num_envs(&self) -> usize {
        self.slots.len()
    }

    /// Length of one observation.
    #[getter]
    fn obs_size(&self) -> usize {
        self.obs_size
    }

    /// Control steps in a full episode (of the first plan).
    #[getter]
    fn max_steps(&self) -> usize {
        self.slots[0].episode.max_steps()
    }

    /// Control period (s).
    #[getter]
    fn dt_s(&self) -> f64 {
        self.slots[0].episode.dt()
    }

    /// Resets every environment (environment i's generator seeded with `seeds[i]` when given)
    /// and returns the observations, `N × obs_size`.
    #[pyo3(signature = (seeds = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seeds: Option<Vec<u64>>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        if let Some(s) = &seeds {
            if s.len() != self.slots.len() {
                return Err(value_error(format!(
                    "{} seeds for {} environments",
                    s.len(),
                    self.slots.len()
                )));
            }
        }
        let (base, replan) = (self.base.clone(), self.replan);
        let obs = obs_array(py, self.slots.len(), self.obs_size);
        // SAFETY: `obs` was just created, C-contiguous, and no other view of it exists until it
        // is returned, after the loop that fills it.
        let rows = unsafe { obs.as_slice_mut() }.expect("a new array is contiguous");
        let slots = &mut self.slots;
        py.detach(|| {
            slots
                .par_iter_mut()
                .zip(rows.par_chunks_mut(self.obs_size))
                .enumerate()
                .for_each(|(i, (s, row))| {
                    if let Some(seeds) = &seeds {
                        s.rng = ChaCha8Rng::seed_from_u64(seeds[i]);
                    }
                    s.reset(&base, replan);
                    row.copy_from_slice(s.episode.obs());
                })
        });
        Ok(obs)
    }

    /// One control step of every environment (autoreset as the module says). Returns
    /// `(observations, rewards, terminated, truncated, info)`; `info` holds per environment
    /// `t` (s), `contacts`, `in_contact`, `tracking_error` (m), `diverged` (bool) and
    /// `reset` (the step was an autoreset).
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f32>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyDict>,
    )> {
        let actions = self.actions(actions)?;
        // The name is formatted only for a refused action (not one string per environment
        // per step).
        if let Some(i) = actions
            .iter()
            .position(|a| !a.iter().all(|x| x.is_finite()))
        {
            crate::env::finite_action(&format!("actions[{i}]"), actions[i])?;
        }
        let (base, replan) = (self.base.clone(), self.replan);
        let n = self.slots.len();
        let min_len = (n / (4 * rayon::current_num_threads())).max(1);
        let obs = obs_array(py, n, self.obs_size);
        // SAFETY: as in `reset`.
        let rows = unsafe { obs.as_slice_mut() }.expect("a new array is contiguous");
        let (slots, outs) = (&mut self.slots, &mut self.outs);
        py.detach(|| {
            slots
                .par_iter_mut()
                .zip(outs.par_iter_mut())
                .zip(actions.par_iter())
                .zip(rows.par_chunks_mut(self.obs_size))
                .with_min_len(min_len)
                .for_each(|(((s, o), a), row)| {
                    if s.pending_reset || s.episode.done() {
                        s.reset(&base, replan);
                        *o = Out {
                            reset: true,
                            ..Out::default()
                        };
                    } else {
                        let r = s.episode.step(*a);
                        *o = Out {
                            reward: r.reward,
                            terminated: r.terminated,
                            truncated: r.truncated,
                            diverged: r.diverged.is_some(),
                            ..Out::default()
                        };
                        s.pending_reset = r.terminated || r.truncated;
                    }
                    *o = o.with_info(s);
                    row.copy_from_slice(s.episode.obs());
                })
        });
        let info = PyDict::new(py);
        let outs = &self.outs;
        let col = |f: fn(&Out) -> f64| -> Vec<f64> { outs.iter().map(f).collect() };
        let flag = |f: fn(&Out) -> bool| -> Vec<bool> { outs.iter().map(f).collect() };
        info.set_item("t", PyArray1::from_vec(py, col(|o| o.t)))?;
        info.set_item(
            "tracking_error",
            PyArray1::from_vec(py, col(|o| o.tracking_error)),
        )?;
        let contacts: Vec<i64> = outs.iter().map(|o| o.contacts).collect();
        info.set_item("contacts", PyArray1::from_vec(py, contacts))?;
        info.set_item("in_contact", PyArray1::from_vec(py, flag(|o| o.in_contact)))?;
        info.set_item("diverged", PyArray1::from_vec(py, flag(|o| o.diverged)))?;
        info.set_item("reset", PyArray1::from_vec(py, flag(|o| o.reset)))?;
        let rewards = col(|o| o.reward);
        Ok((
            obs,
            PyArray1::from_vec(py, rewards),
            PyArray1::from_vec(py, flag(|o| o.terminated)),
            PyArray1::from_vec(py, flag(|o| o.truncated)),
            info,
        ))
    }
}
