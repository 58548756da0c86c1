//! Compiled inner loops of the handover planner, for Python.
//!
//! Why: the planner's online HSMM step (readout, forward recursion, GMR mixture) is a few
//! thousand multiply-adds. Written in numpy it costs numpy's per-call overhead, about a
//! microsecond for each of a few dozen calls, not arithmetic; here it is one call.
//! `shared.learning.forward.OnlineForward` is its Python face and says what it computes.

mod forward;
mod readout;

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use forward::Forward;
use readout::Readout;

fn flat(name: &str, rows: Vec<Vec<f64>>, width: usize) -> PyResult<Vec<f64>> {
    if rows.iter().any(|row| row.len() != width) {
        return Err(PyValueError::new_err(format!("{name}: every row must have {width} values")));
    }
    finite(name, rows.concat())
}

fn finite(name: &str, values: Vec<f64>) -> PyResult<Vec<f64>> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(values)
    } else {
        Err(PyValueError::new_err(format!("{name} must be finite")))
    }
}

fn probabilities(name: &str, values: &[f64]) -> PyResult<()> {
    if values.iter().all(|&v| v >= 0.0) {
        Ok(())
    } else {
        Err(PyValueError::new_err(format!("{name} must not be negative")))
    }
}

fn expect_len(name: &str, values: &[f64], len: usize) -> PyResult<()> {
    if values.len() == len {
        Ok(())
    } else {
        Err(PyValueError::new_err(format!("{name} must have {len} values, got {}", values.len())))
    }
}

/// The online explicit-duration HSMM forward step, optionally preceded by the planner's
/// affine readout (emission log-densities and GMR means from raw features) and followed by
/// the GMR mixture.
#[pyclass(module = "handover_native")]
struct OnlineHsmm {
    forward: Forward,
    readout: Option<Readout>,
    log_b: Vec<f64>,
}

#[pymethods]
impl OnlineHsmm {
    /// pmf, survival: (D, K) duration probabilities; transition (K, K); init (K,);
    /// readout: (weights (K (Din + Dout), Din), offsets, log_norm (K,), Dout) or None.
    #[new]
    #[pyo3(signature = (pmf, survival, transition, init, readout=None))]
    fn new(
        pmf: Vec<Vec<f64>>,
        survival: Vec<Vec<f64>>,
        transition: Vec<Vec<f64>>,
        init: Vec<f64>,
        readout: Option<(Vec<Vec<f64>>, Vec<f64>, Vec<f64>, usize)>,
    ) -> PyResult<Self> {
        let (k, max_steps) = (init.len(), pmf.len());
        if k == 0 || max_steps < 2 || survival.len() != max_steps || transition.len() != k {
            return Err(PyValueError::new_err(format!(
                "need K >= 1 states and D >= 2 duration steps: pmf and survival (D, K), transition (K, K), init (K,); \
                 got K = {k}, {max_steps} pmf rows, {} survival rows, {} transition rows",
                survival.len(),
                transition.len()
            )));
        }
        let (pmf, survival) = (flat("pmf", pmf, k)?, flat("survival", survival, k)?);
        let (transition, init) = (flat("transition", transition, k)?, finite("init", init)?);
        for (name, values) in [("pmf", &pmf), ("survival", &survival), ("transition", &transition), ("init", &init)] {
            probabilities(name, values)?;
        }
        let readout = match readout {
            None => None,
            Some((weights, offsets, log_norm, d_out)) => {
                let d_in = weights.first().map_or(0, Vec::len);
                if d_in == 0 || weights.len() != k * (d_in + d_out) {
                    return Err(PyValueError::new_err(format!(
                        "readout weights must be (K (Din + Dout), Din) = ({k} (Din + {d_out}), Din) with Din >= 1"
                    )));
                }
                let weights = flat("readout weights", weights, d_in)?;
                let offsets = finite("readout offsets", offsets)?;
                let log_norm = finite("readout log_norm", log_norm)?;
                expect_len("readout offsets", &offsets, k * (d_in + d_out))?;
                expect_len("readout log_norm", &log_norm, k)?;
                Some(Readout::new(d_in, d_out, weights, offsets, log_norm))
            }
        };
        Ok(OnlineHsmm { forward: Forward::new(k, max_steps, pmf, survival, transition, init), readout, log_b: vec![0.0; k] })
    }

    /// Consume one emission log-likelihood per state; return h_t (K,).
    fn step(&mut self, log_b: Vec<f64>) -> PyResult<Vec<f64>> {
        expect_len("log_b", &log_b, self.forward.n_states())?;
        let mut h = vec![0.0; log_b.len()];
        self.forward.step(&log_b, &mut h);
        Ok(h)
    }

    /// Consume one raw feature vector (Din,): the readout, the forward step and the GMR
    /// mixture. Returns (h_t (K,), the mixed output (Dout,)).
    fn step_features(&mut self, x: Vec<f64>) -> PyResult<(Vec<f64>, Vec<f64>)> {
        let readout = self.readout.as_mut().ok_or_else(|| PyValueError::new_err("built without a readout"))?;
        expect_len("features", &x, readout.d_in())?;
        readout.apply(&x, &mut self.log_b);
        let mut h = vec![0.0; self.log_b.len()];
        self.forward.step(&self.log_b, &mut h);
        let mut out = vec![0.0; readout.d_out()];
        readout.mix(&h, &mut out);
        Ok((h, out))
    }

    /// The readout alone, no state change: (log b (K,), per-state output means (K, Dout)).
    fn readout(&mut self, x: Vec<f64>) -> PyResult<(Vec<f64>, Vec<Vec<f64>>)> {
        let readout = self.readout.as_mut().ok_or_else(|| PyValueError::new_err("built without a readout"))?;
        expect_len("features", &x, readout.d_in())?;
        let mut log_b = vec![0.0; self.log_b.len()];
        readout.apply(&x, &mut log_b);
        Ok((log_b, readout.per_state().chunks_exact(readout.d_out()).map(<[f64]>::to_vec).collect()))
    }

    /// Forget every observation: the next step starts from the prior.
    fn reset(&mut self) {
        self.forward.reset();
    }

    /// log p(y_0..y_t) since the last reset or restart.
    #[getter]
    fn log_likelihood(&self) -> f64 {
        self.forward.log_likelihood
    }

    /// Bytes carried between steps: independent of how long it runs.
    #[getter]
    fn state_bytes(&self) -> usize {
        self.forward.state_bytes()
    }

}

#[pymodule]
fn handover_native(module: &Bound<'_, PyModule>) -> PyResult<()> {
    module.add_class::<OnlineHsmm>()
}
