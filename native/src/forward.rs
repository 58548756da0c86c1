//! The explicit-duration HSMM forward step, in scaled probabilities.
//!
//! The recursion and its scaling are those of `shared.learning.forward` (its module and
//! `OnlineForward` docstrings derive them): `weights[d * k + j]` is proportional to
//! S_{t-d}(j) prod_{s=t-d..t} b_j(y_s) for the last `max_steps` segment starts, newest first,
//! with one factor shared by every entry, so F_t, A_t and h_t = A_t / sum A_t follow from
//! sums of the weights times the duration pmf and survival.

/// Forward state of one HSMM over a window of `max_steps` segment starts.
pub struct Forward {
    k: usize,
    max_steps: usize,
    pmf: Vec<f64>,
    survival: Vec<f64>,
    transition: Vec<f64>,
    init: Vec<f64>,
    weights: Vec<f64>,
    next_start: Vec<f64>,
    scale: Vec<f64>,
    end: Vec<f64>,
    log_last_total: f64,
    /// log p(y_0..y_t), accumulated from the scale factors; 0 after a restart.
    pub log_likelihood: f64,
}

impl Forward {
    /// `pmf` and `survival` are (max_steps, k) row-major, `transition` (k, k); all checked by
    /// the caller (finite, shapes agree).
    pub fn new(k: usize, max_steps: usize, pmf: Vec<f64>, survival: Vec<f64>, transition: Vec<f64>, init: Vec<f64>) -> Self {
        let mut forward = Forward {
            k,
            max_steps,
            pmf,
            survival,
            transition,
            next_start: init.clone(),
            init,
            weights: vec![0.0; max_steps * k],
            scale: vec![0.0; k],
            end: vec![0.0; k],
            log_last_total: 0.0,
            log_likelihood: 0.0,
        };
        forward.reset();
        forward
    }

    pub fn n_states(&self) -> usize {
        self.k
    }

    /// Bytes carried from one step to the next (the window and the next segment starts).
    pub fn state_bytes(&self) -> usize {
        (self.weights.len() + self.next_start.len()) * std::mem::size_of::<f64>()
    }

    /// Forget every observation: the next step starts from the prior.
    pub fn reset(&mut self) {
        self.weights.fill(0.0);
        self.next_start.copy_from_slice(&self.init);
        self.log_last_total = 0.0;
        self.log_likelihood = 0.0;
    }

    /// Consume one emission log-likelihood per state and write h_t into `h`. An observation
    /// impossible under every state (NaN, +inf, all -inf, or every weight zero) restarts the
    /// filter and writes the prior; returns false then.
    pub fn step(&mut self, log_b: &[f64], h: &mut [f64]) -> bool {
        let k = self.k;
        let mut peak = f64::NEG_INFINITY;
        let mut has_nan = false;
        for &value in log_b {
            has_nan |= value.is_nan();
            peak = peak.max(value);
        }
        if has_nan || !peak.is_finite() {
            return self.restart(h);
        }
        let shift = peak + self.log_last_total; // b_t / (max b_t x last total)
        for (scale, &value) in self.scale.iter_mut().zip(log_b) {
            *scale = normal_or_zero((value - shift).exp());
        }
        self.weights.copy_within(0..(self.max_steps - 1) * k, k); // every start one step older
        self.weights[..k].copy_from_slice(&self.next_start); // a segment starting now
        self.end.fill(0.0);
        h.fill(0.0); // the occupancy A_t, normalised below
        for d in 0..self.max_steps {
            let row = d * k..(d + 1) * k;
            let (weights, pmf, survival) = (&mut self.weights[row.clone()], &self.pmf[row.clone()], &self.survival[row]);
            for j in 0..k {
                let w = normal_or_zero(weights[j] * self.scale[j]);
                weights[j] = w;
                self.end[j] += w * pmf[j];
                h[j] += w * survival[j];
            }
        }
        let total: f64 = h.iter().sum();
        if !(total.is_finite() && total > 0.0) {
            return self.restart(h);
        }
        self.log_last_total = total.ln();
        self.log_likelihood += peak + self.log_last_total;
        for (j, next) in self.next_start.iter_mut().enumerate() {
            *next = (0..k).map(|i| self.end[i] * self.transition[i * k + j]).sum();
        }
        for value in h.iter_mut() {
            *value /= total;
        }
        true
    }

    fn restart(&mut self, h: &mut [f64]) -> bool {
        self.reset();
        h.copy_from_slice(&self.init);
        false
    }
}

/// Subnormal numbers (below 2.2e-308) cost a hundred times a normal multiply on x86; a
/// weight that small is over 300 orders of magnitude below the best hypothesis (~1), so
/// it is set to zero, as the next few steps' underflow would anyway.
#[inline]
fn normal_or_zero(value: f64) -> f64 {
    if value < f64::MIN_POSITIVE {
        0.0
    } else {
        value
    }
}
