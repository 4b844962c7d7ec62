"""Ocean-wave disturbance of the paper (eqs. (4)-(5)): a second-order wave filter plus a bias.

Per axis i in X, Y, Z of the body frame::

    z1' = z2,  z2' = -w0^2 z1 - 2 xi w0 z2 + Kw w_i,   tau_w_i = z2 + d_i,

w_i zero-mean white noise held over each sample, d_i a Wiener process saturated to
[-bias_limit, bias_limit]. The filter is discretised exactly (zero-order hold), so
the realisation depends on the seed and the sample time only, not on the plant's
integration step. The force is held over each control sample and is the one the
plant reports as applied.
"""

from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

from auv_msgs_py.core.params import Section

SAMPLES_PER_DRAW = 256      # samples whose white noise and bias increments are drawn from the generator at once


@dataclass(frozen=True)
class WaveParameters:
    """`waves.*`: the wave filter of eqs. (4)-(5), its noise and the bias.

    Attributes
    ----------
    enabled : bool
        Apply the wave disturbance.
    seed : int
        The seed of the wave realisation.
    shared_axes : bool
        One realisation on X, Y and Z (the paper: tau_w_X = tau_w_Y = tau_w_Z), or one per axis.
    damping_ratio : float
        xi [-].
    peak_frequency : float
        w0 [rad/s].
    gain : float
        Kw (the schema's unit: N).
    noise_std : float
        Standard deviation of w_i (the schema's unit: -).
    bias_limit : float
        The bound on abs(d_i) [N].
    bias_rate_std : float
        Intensity of the Wiener bias: its increment over Ts has std bias_rate_std sqrt(Ts) [N/sqrt(s)];
        the paper gives no value.

    Examples
    --------
    >>> from auv_msgs_py.core.params import load_parameter_file, package_config
    >>> waves = load_parameter_file(package_config("auv_sim") / "paper.yaml")["waves"]
    >>> WaveParameters.from_section(Section(waves, "waves")) == WaveParameters()   # the defaults are the paper preset's
    True
    """

    enabled: bool = True
    seed: int = 1
    shared_axes: bool = True       # the paper: tau_w_X = tau_w_Y = tau_w_Z
    damping_ratio: float = 0.2573
    peak_frequency: float = 0.8    # rad/s
    gain: float = 1.5
    noise_std: float = 0.15
    bias_limit: float = 100.0      # N
    bias_rate_std: float = 3.0     # N/sqrt(s); the paper gives no value

    @classmethod
    def from_section(cls, section: Section):
        """Read `waves.*` (peak_frequency_radps [rad/s], bias_limit_n [N], bias_rate_std_n_per_sqrt_s, ...).

        Parameters
        ----------
        section : Section
            The `waves` section of a parameter file.

        Returns
        -------
        WaveParameters
        """
        params = cls(
            enabled=section.flag("enabled"),
            seed=section.integer("seed"),
            shared_axes=section.flag("shared_axes"),
            damping_ratio=section.number("damping_ratio"),
            peak_frequency=section.number("peak_frequency_radps"),
            gain=section.number("gain"),
            noise_std=section.number("noise_std"),
            bias_limit=section.number("bias_limit_n"),
            bias_rate_std=section.number("bias_rate_std_n_per_sqrt_s"),
        )
        section.finish()
        return params


class WaveDisturbance:
    """Seeded wave force [X Y Z 0 0 0] in the body frame, one value per control sample.

    Parameters
    ----------
    params : WaveParameters
        The filter, the noise and the seed.
    sample_time : float
        Ts, the sample over which w_i and the force are held [s].

    Examples
    --------
    >>> waves = WaveDisturbance(WaveParameters(seed=3), sample_time=0.1)
    >>> forces = np.array([waves.step() for _ in range(600)])             # a minute of waves
    >>> again = WaveDisturbance(WaveParameters(seed=3), sample_time=0.1)
    >>> np.array_equal(forces, [again.step() for _ in range(600)])         # reproducible by seed
    True
    >>> np.array_equal(forces[:, 0], forces[:, 2]), bool(np.all(forces[:, 3:] == 0.0))   # X = Y = Z; no moment
    (True, True)
    >>> other = WaveDisturbance(WaveParameters(seed=4), sample_time=0.1)
    >>> np.array_equal(forces, [other.step() for _ in range(600)])
    False
    """

    def __init__(self, params: WaveParameters, sample_time):
        self.params = params
        w0, xi = params.peak_frequency, params.damping_ratio
        # Exact ZOH discretisation of [A B; 0 0] over one sample.
        augmented = np.zeros((3, 3))
        augmented[:2, :2] = [[0.0, 1.0], [-w0 * w0, -2.0 * xi * w0]]
        augmented[1, 2] = params.gain
        phi = expm(augmented * sample_time)
        self._a_d, self._b_d = phi[:2, :2], phi[:2, 2]
        self._b_d_values = self._b_d.tolist()
        self._bias_step_std = params.bias_rate_std * np.sqrt(sample_time)    # [N] over one sample
        self._channels = 1 if params.shared_axes else 3
        self._rng = np.random.default_rng(params.seed)
        self._draws, self._drawn = [], 0   # standard normals drawn ahead, in the generator's order; how many used
        self._filter_rows = [[0.0] * self._channels, [0.0] * self._channels]     # [z1; z2] per channel, floats
        self._bias = [0.0] * self._channels

    def step(self):
        """The wave force for the coming sample, then one exact ZOH step of eqs. (4)-(5).

        On Python floats but for the filter's matrix product (numpy's, whose summation is the BLAS's):
        numpy's per-call cost on one to three channels was several times the arithmetic, and these are
        its operations in its order, so the realisation is the same bit for bit.

        Returns
        -------
        tau_w : ndarray, shape (6,)
            [tau_w_X tau_w_Y tau_w_Z 0 0 0] in the body frame (FRD) [N]: the filter output z2
            plus the bias d, held over the sample (zeros when the waves are off).
        """
        if not self.params.enabled:
            return np.zeros(6)
        channels = self._channels
        per_channel = [z2 + d for z2, d in zip(self._filter_rows[1], self._bias)]
        force = np.array([*(per_channel if channels == 3 else per_channel * 3), 0.0, 0.0, 0.0])
        # The white noise w_i, then the bias's increment, in the generator's order (its standard normals are
        # the same drawn one sample or many samples at a time), each loc + scale z as Generator.normal(0.0,
        # scale) makes it.
        if self._drawn == len(self._draws):
            self._draws, self._drawn = self._rng.standard_normal(2 * channels * SAMPLES_PER_DRAW).tolist(), 0
        draws = self._draws[self._drawn:self._drawn + 2 * channels]
        self._drawn += 2 * channels
        noise = [0.0 + self.params.noise_std * z for z in draws[:channels]]
        bias_step = [0.0 + self._bias_step_std * z for z in draws[channels:]]
        held = self._a_d.dot(np.array(self._filter_rows)).tolist()     # ndarray.dot: @'s BLAS product
        self._filter_rows = [[value + b * w for value, w in zip(row, noise)] for row, b in zip(held, self._b_d_values)]
        self._bias = _bounded([d + step for d, step in zip(self._bias, bias_step)], self.params.bias_limit)
        return force


def _bounded(values, limit):
    """np.clip(values, -limit, limit) of a list of floats, as a list. With a bound above zero on Python
    floats (where two floats tie they are equal, of one sign); with a zero bound numpy's own clip, whose
    sign of a zero result is its loop's."""
    if limit > 0.0:
        return [min(max(value, -limit), limit) for value in values]
    return np.clip(np.array(values), -limit, limit).tolist()
