//! `snake_gym._core`: the crawling task of `snake-env` for Python. The Gymnasium classes are in
//! `snake_gym/` and wrap [`VecCore`]; this module holds the Rust side: one [`snake_env::VecEnv`],
//! stepped with the interpreter released, into numpy arrays that it allocated once and overwrites at
//! every step.
//!
//! Everything a caller passes is checked here, and refused as `ValueError` (a value out of range or
//! of the wrong shape) or `TypeError` (the wrong type), with the Rust message: nothing panics across
//! the boundary.

use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use snake_env::{Buffers, End, EnvError, SnakeEnv, StepInfo, StepOut, Task, Terms, VecEnv};

fn value_error(e: EnvError) -> PyErr {
    PyValueError::new_err(e.0)
}

/// A buffer numpy cannot lend as one slice (not contiguous, say).
fn slice_error(e: numpy::AsSliceError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// The names of [`End`] as `snake train`'s episode log writes them, in the order of the codes in
/// `VecCore.end` (-1: the episode goes on).
const ENDS: [End; 5] = [End::Lateral, End::LostContact, End::TooSlow, End::NonFinite, End::TimeLimit];

fn end_code(end: Option<End>) -> i8 {
    end.and_then(|e| ENDS.iter().position(|&x| x == e)).map_or(-1, |i| i as i8)
}

fn end_name(end: End) -> String {
    // The serde names, which `episodes.jsonl` carries.
    serde_json::to_value(end).ok().and_then(|v| v.as_str().map(str::to_owned)).unwrap_or_default()
}

/// The task from the keyword arguments, refused with the environment's own message.
#[allow(clippy::too_many_arguments)]
fn task(
    modules: i64,
    surface: String,
    faults: Option<String>,
    randomise: f64,
    course: String,
    episode_seconds: f64,
    physics_ms: Option<f64>,
    residual: bool,
) -> PyResult<Task> {
    let modules = u8::try_from(modules)
        .map_err(|_| PyValueError::new_err(format!("modules={modules}: a robot has 4 to 16 modules")))?;
    Ok(Task {
        modules,
        faults: faults.unwrap_or_else(|| "none".into()),
        surface,
        randomise: randomise as f32,
        course,
        episode_seconds: episode_seconds as f32,
        physics_ms: physics_ms.map(|ms| ms as f32),
        residual,
    })
}

fn count(name: &str, value: i64, least: i64) -> PyResult<usize> {
    usize::try_from(value)
        .ok()
        .filter(|&v| v as i64 >= least)
        .ok_or_else(|| PyValueError::new_err(format!("{name}={value}: at least {least}")))
}

/// `num_envs` environments of one task, stepped together in Rust threads.
#[pyclass(module = "snake_gym._core")]
struct VecCore {
    env: VecEnv,
    infos: Vec<StepInfo>,
    /// `[num_envs, observation_len]` float32: the observations of the last reset or step.
    #[pyo3(get)]
    observations: Py<PyArray2<f32>>,
    /// `[num_envs]` float64.
    #[pyo3(get)]
    rewards: Py<PyArray1<f64>>,
    /// `[num_envs]` bool: the episode failed at this step.
    #[pyo3(get)]
    terminated: Py<PyArray1<bool>>,
    /// `[num_envs]` bool: the episode reached its time limit at this step.
    #[pyo3(get)]
    truncated: Py<PyArray1<bool>>,
    /// `[num_envs, 8]` float64: the reward's terms, in the order of `TERMS`.
    #[pyo3(get)]
    terms: Py<PyArray2<f64>>,
    /// `[num_envs]` int8: why the episode ended, an index into `ENDS`, or -1.
    #[pyo3(get)]
    end: Py<PyArray1<i8>>,
    /// `[num_envs]` bool: this step was an autoreset (its action was not applied).
    #[pyo3(get)]
    autoreset: Py<PyArray1<bool>>,
    /// `[num_envs]` uint32: action components clamped into [-1, 1] at this step.
    #[pyo3(get)]
    clipped: Py<PyArray1<u32>>,
    /// The residual base the actions are added to, as the policy file's `residual` metadata holds
    /// it (JSON), or None.
    #[pyo3(get)]
    residual_base: Option<String>,
}

#[pymethods]
impl VecCore {
    #[new]
    #[pyo3(signature = (num_envs, modules=9, surface="training".to_string(), faults=None, randomise=0.5,
        course="straight".to_string(), episode_seconds=20.0, physics_ms=None, threads=None, residual=false))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        num_envs: i64,
        modules: i64,
        surface: String,
        faults: Option<String>,
        randomise: f64,
        course: String,
        episode_seconds: f64,
        physics_ms: Option<f64>,
        threads: Option<i64>,
        residual: bool,
    ) -> PyResult<Self> {
        let n = count("num_envs", num_envs, 1)?;
        let config =
            task(modules, surface, faults, randomise, course, episode_seconds, physics_ms, residual)?
                .config()
                .map_err(value_error)?;
        let residual_base = config
            .residual
            .map(|base| serde_json::to_string(&base))
            .transpose()
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let mut env = py.detach(|| VecEnv::new(&config, n)).map_err(value_error)?;
        if let Some(t) = threads {
            env.set_threads(count("threads", t, 1)?);
        }
        let obs = env.observation_len();
        Ok(Self {
            infos: vec![StepInfo::default(); n],
            observations: PyArray2::zeros(py, [n, obs], false).unbind(),
            rewards: PyArray1::zeros(py, n, false).unbind(),
            terminated: PyArray1::zeros(py, n, false).unbind(),
            truncated: PyArray1::zeros(py, n, false).unbind(),
            terms: PyArray2::zeros(py, [n, Terms::NAMES.len()], false).unbind(),
            end: PyArray1::from_vec(py, vec![-1; n]).unbind(),
            autoreset: PyArray1::zeros(py, n, false).unbind(),
            clipped: PyArray1::zeros(py, n, false).unbind(),
            residual_base,
            env,
        })
    }

    #[getter]
    fn num_envs(&self) -> usize {
        self.env.num_envs()
    }

    #[getter]
    fn observation_len(&self) -> usize {
        self.env.observation_len()
    }

    #[getter]
    fn action_len(&self) -> usize {
        self.env.action_len()
    }

    /// Each environment's current episode's seed.
    #[getter]
    fn seeds(&self) -> Vec<u64> {
        self.env.seeds().to_vec()
    }

    /// Resets every environment (from `seed + i`, or each from its next seed) into `observations`.
    #[pyo3(signature = (seed=None))]
    fn reset(&mut self, py: Python<'_>, seed: Option<u64>) -> PyResult<()> {
        let mut obs = self.observations.bind(py).readwrite();
        let obs = obs.as_slice_mut().map_err(|e| PyValueError::new_err(e.to_string()))?;
        let env = &mut self.env;
        py.detach(|| env.reset(seed, obs)).map_err(value_error)?;
        self.infos.fill(StepInfo::default());
        self.publish_infos(py)
    }

    /// One step of every environment with `actions`, a `[num_envs, action_len]` float32 or float64
    /// array; the results are in the arrays.
    fn step(&mut self, py: Python<'_>, actions: &Bound<'_, PyAny>) -> PyResult<()> {
        let (n, a) = (self.env.num_envs(), self.env.action_len());
        let actions = actions_f32(actions, n, a)?;
        let mut obs = self.observations.bind(py).readwrite();
        let mut rewards = self.rewards.bind(py).readwrite();
        let mut terminated = self.terminated.bind(py).readwrite();
        let mut truncated = self.truncated.bind(py).readwrite();
        let out = StepOut {
            observations: obs.as_slice_mut().map_err(slice_error)?,
            rewards: rewards.as_slice_mut().map_err(slice_error)?,
            terminated: terminated.as_slice_mut().map_err(slice_error)?,
            truncated: truncated.as_slice_mut().map_err(slice_error)?,
            infos: &mut self.infos,
        };
        let env = &mut self.env;
        py.detach(|| env.step(&actions, out)).map_err(value_error)?;
        self.publish_infos(py)
    }

    /// The summaries of the episodes that ended at the last step, as `(env, JSON)` pairs: the
    /// fields of a line of `snake train`'s `episodes.jsonl`.
    fn finished_episodes(&self) -> PyResult<Vec<(usize, String)>> {
        (self.infos.iter().enumerate())
            .filter_map(|(i, info)| info.episode.as_ref().map(|e| (i, e)))
            .map(|(i, e)| {
                serde_json::to_string(e).map(|s| (i, s)).map_err(|e| PyValueError::new_err(e.to_string()))
            })
            .collect()
    }
}

impl VecCore {
    fn publish_infos(&self, py: Python<'_>) -> PyResult<()> {
        let mut terms = self.terms.bind(py).readwrite();
        let mut end = self.end.bind(py).readwrite();
        let mut autoreset = self.autoreset.bind(py).readwrite();
        let mut clipped = self.clipped.bind(py).readwrite();
        let (terms, end) =
            (terms.as_slice_mut().map_err(slice_error)?, end.as_slice_mut().map_err(slice_error)?);
        let autoreset = autoreset.as_slice_mut().map_err(slice_error)?;
        let clipped = clipped.as_slice_mut().map_err(slice_error)?;
        for (i, info) in self.infos.iter().enumerate() {
            if let Some(row) = terms.get_mut(i * Terms::NAMES.len()..(i + 1) * Terms::NAMES.len()) {
                row.copy_from_slice(&info.terms.values());
            }
            end[i] = end_code(info.end);
            autoreset[i] = info.reset;
            clipped[i] = info.clipped;
        }
        Ok(())
    }
}

/// The actions as one row-major f32 buffer: float32 arrays are read in place, float64 ones
/// converted; any other type, or another shape, is refused.
fn actions_f32(actions: &Bound<'_, PyAny>, n: usize, a: usize) -> PyResult<Vec<f32>> {
    let shape_error = |shape: &[usize]| {
        PyValueError::new_err(format!(
            "actions of shape {shape:?}: expected ({n}, {a}), one row per environment"
        ))
    };
    if let Ok(x) = actions.extract::<PyReadonlyArray2<'_, f32>>() {
        if x.shape() != [n, a] {
            return Err(shape_error(x.shape()));
        }
        return Ok(x.as_array().iter().copied().collect());
    }
    if let Ok(x) = actions.extract::<PyReadonlyArray2<'_, f64>>() {
        if x.shape() != [n, a] {
            return Err(shape_error(x.shape()));
        }
        return Ok(x.as_array().iter().map(|&v| v as f32).collect());
    }
    let described = match actions.getattr("dtype") {
        Ok(dtype) => format!("an array of {} with {} dimensions", dtype, actions.getattr("ndim")?),
        Err(_) => format!("a {}", actions.get_type().name()?),
    };
    Err(PyTypeError::new_err(format!(
        "actions: expected a float32 or float64 numpy array of shape ({n}, {a}), got {described}"
    )))
}

/// A reference episode: observations, rewards, and the end.
type Reference<'py> = (Bound<'py, PyArray2<f32>>, Bound<'py, PyArray1<f64>>, Option<String>);

/// The plain Rust environment's episode for `seed` and `actions` (`[steps, action_len]`), as
/// `snake train` steps it: observations `[steps + 1, observation_len]`, rewards `[steps]` and the end
/// of the last step (or `None`). The reference the Python environments are checked against.
#[pyfunction]
#[pyo3(signature = (seed, actions, modules=9, surface="training".to_string(), faults=None, randomise=0.5,
    course="straight".to_string(), episode_seconds=20.0, physics_ms=None, residual=false))]
#[allow(clippy::too_many_arguments)]
fn reference_episode<'py>(
    py: Python<'py>,
    seed: u64,
    actions: PyReadonlyArray2<'py, f32>,
    modules: i64,
    surface: String,
    faults: Option<String>,
    randomise: f64,
    course: String,
    episode_seconds: f64,
    physics_ms: Option<f64>,
    residual: bool,
) -> PyResult<Reference<'py>> {
    let config = task(modules, surface, faults, randomise, course, episode_seconds, physics_ms, residual)?
        .config()
        .map_err(value_error)?;
    let mut env = SnakeEnv::new(config).map_err(value_error)?;
    let mut observations = vec![env.reset(seed).map_err(value_error)?];
    let mut rewards = Vec::new();
    let mut end = None;
    for action in actions.as_array().rows() {
        let step = env.step(&action.to_vec());
        observations.push(step.observation);
        rewards.push(f64::from(step.reward));
        end = step.end;
        if end.is_some() {
            break;
        }
    }
    let observations =
        PyArray2::from_vec2(py, &observations).map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok((observations, PyArray1::from_vec(py, rewards), end.map(end_name)))
}

/// Transitions per second of [`VecEnv`] stepped from Rust alone, with the actions
/// `sin(2π · 0.8 t + joint)`: the figure the binding's throughput is compared with.
#[pyfunction]
#[pyo3(signature = (num_envs, steps, modules=9, threads=None))]
fn rust_throughput(
    py: Python<'_>,
    num_envs: i64,
    steps: i64,
    modules: i64,
    threads: Option<i64>,
) -> PyResult<f64> {
    let (n, steps) = (count("num_envs", num_envs, 1)?, count("steps", steps, 1)?);
    let config = task(modules, "training".into(), None, 0.5, "straight".into(), 20.0, None, false)?
        .config()
        .map_err(value_error)?;
    let mut env = VecEnv::new(&config, n).map_err(value_error)?;
    if let Some(t) = threads {
        env.set_threads(count("threads", t, 1)?);
    }
    let act_len = env.action_len();
    py.detach(|| {
        let mut buffers = Buffers::new(&env);
        env.reset(Some(0), &mut buffers.observations)?;
        let start = std::time::Instant::now();
        for k in 0..steps {
            let t = k as f32 * 0.02;
            let actions: Vec<f32> = (0..n * act_len)
                .map(|i| (std::f32::consts::TAU * 0.8 * t + (i % act_len) as f32).sin())
                .collect();
            env.step(&actions, buffers.out())?;
        }
        Ok((steps * n) as f64 / start.elapsed().as_secs_f64())
    })
    .map_err(value_error)
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<VecCore>()?;
    m.add_function(wrap_pyfunction!(reference_episode, m)?)?;
    m.add_function(wrap_pyfunction!(rust_throughput, m)?)?;
    m.add("TERMS", Terms::NAMES.to_vec())?;
    m.add("ENDS", ENDS.map(end_name).to_vec())?;
    m.add("SURFACES", snake_env::surfaces())?;
    Ok(())
}
