//! The planner's affine readout of one raw feature vector (`shared.learning.readout`
//! derives it): `y = weights @ x + offsets` holds every state's whitened residual (d_in
//! each), then every state's GMR output mean (d_out each).

/// Per-state emission log-densities and GMR output means, affine in the raw features.
pub struct Readout {
    d_in: usize,
    d_out: usize,
    /// The weights column by column (d_in columns of k (d_in + d_out)): the product then
    /// adds one column at a time into every row, independent sums the compiler vectorises,
    /// instead of a chain of dependent additions per row (three times slower).
    columns: Vec<f64>,
    offsets: Vec<f64>,
    log_norm: Vec<f64>,
    y: Vec<f64>,
}

impl Readout {
    /// `weights` is (k (d_in + d_out), d_in) row-major; checked by the caller.
    pub fn new(d_in: usize, d_out: usize, weights: Vec<f64>, offsets: Vec<f64>, log_norm: Vec<f64>) -> Self {
        let rows = offsets.len();
        let columns = (0..d_in).flat_map(|c| (0..rows).map(move |r| (r, c))).map(|(r, c)| weights[r * d_in + c]).collect();
        Readout { d_in, d_out, columns, offsets, log_norm, y: vec![0.0; rows] }
    }

    pub fn d_in(&self) -> usize {
        self.d_in
    }

    pub fn d_out(&self) -> usize {
        self.d_out
    }

    /// Write each state's emission log-density into `log_b`; the per-state output means are
    /// then [`Readout::per_state`].
    pub fn apply(&mut self, x: &[f64], log_b: &mut [f64]) {
        self.y.copy_from_slice(&self.offsets);
        for (column, &value) in self.columns.chunks_exact(self.y.len()).zip(x) {
            for (y, w) in self.y.iter_mut().zip(column) {
                *y += w * value;
            }
        }
        for (state, log_b) in log_b.iter_mut().enumerate() {
            let residual = &self.y[state * self.d_in..(state + 1) * self.d_in];
            *log_b = self.log_norm[state] - 0.5 * residual.iter().map(|r| r * r).sum::<f64>();
        }
    }

    /// (k x d_out) row-major: each state's output mean from the last [`Readout::apply`].
    pub fn per_state(&self) -> &[f64] {
        &self.y[self.log_norm.len() * self.d_in..]
    }

    /// The output means of the last [`Readout::apply`] mixed by the state weights `h`.
    pub fn mix(&self, h: &[f64], out: &mut [f64]) {
        out.fill(0.0);
        for (weight, mean) in h.iter().zip(self.per_state().chunks_exact(self.d_out)) {
            for (o, m) in out.iter_mut().zip(mean) {
                *o += weight * m;
            }
        }
    }
}
