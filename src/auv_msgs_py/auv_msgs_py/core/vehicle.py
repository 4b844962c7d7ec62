"""The vehicle description shared by the plant and the controller.

Fossen's 6-DoF model M nu_dot + C(nu) nu + D(nu) nu + g(eta) = tau (the paper's eq. (2)),
in NED/FRD, with the hydrodynamic derivatives in Fossen's sign convention (added mass
M_A = -diag-ish(X_udot, ...), so that M = M_RB + M_A is positive definite).
The simulator and the MPC build their matrices from the same object, which is
what makes the MPC's chi(eta, nu) exactly the plant's.

Three switches reproduce the model of the authors' simulation (`Naminow_AUV.m` of
github.com/ijimoh200/MPC-for-6DoF-AUVs, folder Chapter7), not physics; each is off
(`fossen`) by default: `vehicle.added_mass_sign: authors_code` (M_A = +[X_udot ...], the
statement `M = MRB + MA` after the added-mass blocks A11..A22; M is then indefinite, which
is reported in `smallest_mass_eigenvalue`, not refused), `vehicle.heave_restoring:
authors_code` (sin(phi) in the heave row of g(eta), the code's `gk`) and
`vehicle.roll_damping: authors_code` (``K_pp |q| p``, the code's `Dk` row 4).

Which point the published inertias (Ixx, Iyy, Izz) = (5.8, 114, 114) kg m^2 are taken about
is a separate choice, `vehicle.inertia_about`. M_RB = [[m I3, -m S(r_g)], [m S(r_g), I_o]]
holds I_o, the inertia about the body origin (Fossen 2021, Ch. 3). Its Schur complement on
the m I3 block is I_o + m S(r_g)^2 = I_c, the inertia about the centre of gravity, so
M_RB > 0 exactly when I_c > 0 (Fossen's Property 3.1, M_RB = M_RB^T > 0, holds for any body):

  * `origin` (default; what `Naminow_AUV.m` does, `I0 = [Ixx 0 0; 0 Iyy 0; 0 0 Izz]` put
    into M_RB as `M22 = I0`): I_o = diag(Ixx, Iyy, Izz). For the published values I_c is then
    indefinite, so is M_RB, and only the added mass makes M > 0 (the numbers:
    docs/differences.md, item 11).
  * `center_of_gravity` (the physical reading): I_c = diag(Ixx, Iyy, Izz), moved to the
    origin by the parallel-axis theorem (Fossen 2021, Ch. 3; Fossen's MSS toolbox `rbody.m`,
    MRB = H' MRB_CG H), I_o = I_c - m S(r_g)^2 = I_c + m (r_g' r_g I3 - r_g r_g'). Then
    M_RB > 0 for every m > 0, I_c > 0 and r_g.
"""

import math
from dataclasses import dataclass

import numpy as np

from auv_msgs_py.core.actuators import ThrusterLayout
from auv_msgs_py.core.compiled_integration import COMPILED, integrate_compiled, integrate_samples_compiled
from auv_msgs_py.core.frames import kinematics, wrap_angle
from auv_msgs_py.core.params import ImplausibleParameters, Section, package_config
from auv_msgs_py.core.schema import ADDED_MASS_KEYS, DAMPING_KEYS

AUTHORS_CODE = "authors_code"   # the value of each switch that reproduces the authors' simulation
CENTER_OF_GRAVITY = "center_of_gravity"     # vehicle.inertia_about: the inertias are the CG's (module docstring)

# The entries M and M^-1 may have when the centres of gravity and buoyancy lie on the body's
# x axis (a port-starboard and top-bottom symmetric hull, as the Naminow-D): surge and roll
# alone, sway with yaw, heave with pitch. `Vehicle.state_derivative` is written out for it.
_SYMMETRIC_PATTERN = np.zeros((6, 6), dtype=bool)
_SYMMETRIC_PATTERN[[0, 1, 1, 2, 2, 3, 4, 4, 5, 5], [0, 1, 5, 2, 4, 3, 2, 4, 1, 5]] = True
NO_MATRIX = (0.0,) * 36     # an absent added-mass or linear-damping matrix (schema.VEHICLE_DESCRIPTION)
SYMMETRY_TOLERANCE = 1e-9   # relative: M_A's entries (i, j) and (j, i) agree to it, written to a few decimals


def vehicle_file(name=None):
    """A vehicle parameter file auv_msgs_py ships (a ROS 2 parameter file): the Naminow-D's, or
    config/vehicles/<name>.yaml.

    Examples
    --------
    >>> vehicle_file().name, vehicle_file().is_file(), vehicle_file("bluerov2_heavy").is_file()
    ('vehicle.yaml', True, True)
    """
    config = package_config("auv_msgs_py")
    return config / "vehicle.yaml" if name is None else config / "vehicles" / f"{name}.yaml"


def skew(vec):
    """S(a) with S(a) b = a x b.

    Parameters
    ----------
    vec : array_like, shape (3,)
        The vector a, in any unit.

    Returns
    -------
    ndarray, shape (3, 3)
        The skew-symmetric matrix S(a), in a's unit.

    Examples
    --------
    >>> a, b = np.array([1.0, 2.0, 3.0]), np.array([-1.0, 0.5, 2.0])
    >>> np.allclose(skew(a) @ b, np.cross(a, b)), np.array_equal(skew(a).T, -skew(a))
    (True, True)
    """
    return np.array([[0.0, -vec[2], vec[1]], [vec[2], 0.0, -vec[0]], [-vec[1], vec[0], 0.0]])


@dataclass(frozen=True)
class VehicleParameters:
    """Physical parameters, SI units; body-frame vectors in FRD about the body origin.

    Attributes
    ----------
    length : float
        Vehicle length L [m].
    width, height : float
        The vehicle's overall width and height [m]: with `length`, the box it is drawn as (`hull`); not in its
        dynamics.
    weight : float
        Weight W = m g [N].
    buoyancy : float
        Buoyancy B [N].
    gravity : float
        Gravitational acceleration g [m/s^2].
    inertia : tuple of 3 float
        (Ixx, Iyy, Izz) [kg m^2] about the point `inertia_about` names (module docstring).
    inertia_products : tuple of 3 float
        (Ixy, Ixz, Iyz) [kg m^2] about the same point, I = [[Ixx, -Ixy, -Ixz], [-Ixy, Iyy, -Iyz],
        [-Ixz, -Iyz, Izz]] (Fossen 2021, Ch. 3); 0 for a body symmetric about two planes.
    center_of_gravity : tuple of 3 float
        r_g, FRD, from the body origin [m].
    center_of_buoyancy : tuple of 3 float
        r_b, FRD, from the body origin [m].
    damping : dict of str to float
        Quadratic damping derivatives by Fossen's names (Xuu, Yvv, Zww, Yrr, Zqq, Mww, Mqq, Nvv, Nrr,
        Kpp), in Fossen's sign; SI units, so that each term (Xuu abs(u) u, ...) is a force [N] or a
        moment [N m].
    added_mass : dict of str to float
        Added-mass derivatives by Fossen's names (Xud, Yvd, Zwd, Kpd, Mqd, Nrd, Yrd, Zqd, Mwd, Nvd), in
        Fossen's sign; SI units [kg, kg m, kg m^2].
    added_mass_matrix : tuple of 36 float
        Added-mass derivatives as a full matrix, row-major, Fossen's sign, added to `added_mass`'s (zeros:
        none beyond them).
    linear_damping : tuple of 36 float
        Linear damping derivatives (Xu, Yv, ... on the diagonal), row-major, Fossen's sign: D_L = -[...]
        [kg/s, kg m/s, kg m^2/s] (zeros: none, as the Naminow-D).
    actuators : ThrusterLayout or None
        The thrusters and the allocation matrix B they make; None for the generalised-force box
        (`input_bound`).
    added_mass_sign, heave_restoring, roll_damping : str
        "fossen" (the default) or "authors_code" each: the authors' simulation, not physics (module
        docstring).
    inertia_about : str
        "origin" (as published and in the authors' code; the default) or "center_of_gravity" (module
        docstring).

    Examples
    --------
    >>> from auv_msgs_py.core.params import load_parameter_file
    >>> params = VehicleParameters.from_section(Section(load_parameter_file(vehicle_file())["vehicle"], "vehicle"))
    >>> params.length, round(params.mass, 1), params.buoyancy - params.weight   # [m], [kg], [N]: it floats
    (3.0, 198.0, 59.0)
    """

    length: float
    width: float
    height: float
    weight: float
    buoyancy: float
    gravity: float
    inertia: tuple          # (Ixx, Iyy, Izz) about the point `inertia_about` names
    center_of_gravity: tuple
    center_of_buoyancy: tuple
    damping: dict           # quadratic damping derivatives, Fossen's names
    added_mass: dict        # added-mass derivatives, Fossen's names
    # The authors' simulation, not physics (module docstring): "fossen" or "authors_code" each.
    added_mass_sign: str = "fossen"
    heave_restoring: str = "fossen"
    roll_damping: str = "fossen"
    # "origin" (as published and in the authors' code) or "center_of_gravity" (module docstring).
    inertia_about: str = "origin"
    inertia_products: tuple = (0.0, 0.0, 0.0)   # (Ixy, Ixz, Iyz) [kg m^2]
    added_mass_matrix: tuple = NO_MATRIX        # added to `added_mass`, row-major, Fossen's sign
    linear_damping: tuple = NO_MATRIX           # row-major, Fossen's sign
    actuators: ThrusterLayout = None            # None: the generalised-force box (input_bound)

    @classmethod
    def from_section(cls, section: Section):
        """Read `vehicle.*` (length_m, width_m, height_m, weight_n, buoyancy_n, gravity_mps2, inertia_kgm2, centres
        in m, ...).

        The parts of a description beyond the Naminow-D's (`inertia_products_kgm2`, `added_mass_matrix`,
        `linear_damping`, `actuators`; schema.VEHICLE_DESCRIPTION) are optional: absent, each is neutral.

        Parameters
        ----------
        section : Section
            The `vehicle` section of a parameter file; every key is read and checked.

        Returns
        -------
        VehicleParameters
            The values in the SI units the keys name.
        """
        damping_section = section.section("quadratic_damping")
        added_section = section.section("added_mass")
        params = cls(
            length=section.number("length_m"),
            width=section.number("width_m"),
            height=section.number("height_m"),
            weight=section.number("weight_n"),
            buoyancy=section.number("buoyancy_n"),
            gravity=section.number("gravity_mps2"),
            inertia=tuple(section.vector("inertia_kgm2")),
            inertia_about=section.text("inertia_about"),
            center_of_gravity=tuple(section.vector("center_of_gravity_m")),
            center_of_buoyancy=tuple(section.vector("center_of_buoyancy_m")),
            damping={key: damping_section.number(key) for key in DAMPING_KEYS},
            added_mass={key: added_section.number(key) for key in ADDED_MASS_KEYS},
            added_mass_sign=section.text("added_mass_sign"),
            heave_restoring=section.text("heave_restoring"),
            roll_damping=section.text("roll_damping"),
            inertia_products=tuple(section.vector("inertia_products_kgm2", [0.0, 0.0, 0.0])),
            added_mass_matrix=tuple(section.vector("added_mass_matrix", list(NO_MATRIX))),
            linear_damping=_damping_matrix(section.vector("linear_damping", list(NO_MATRIX))),
            actuators=ThrusterLayout.from_section(section.section("actuators", {})),
        )
        damping_section.finish()
        added_section.finish()
        section.finish()
        return params

    @property
    def mass(self):
        """The mass m = W / g [kg]."""
        return self.weight / self.gravity

    @property
    def hull(self):
        """The box the vehicle is drawn as (the report's figures, the Foxglove layout): (centre, size) [m].

        The centre is FRD from the body origin, at the centre of buoyancy: the centroid of the volume the hull
        displaces, which is all a description says of where the hull lies about its origin. The size is
        (length, width, height) along the body's x, y and z axes.

        Examples
        --------
        >>> from auv_msgs_py.core.params import load_parameter_file
        >>> data = load_parameter_file(vehicle_file("bluerov2_heavy"))["vehicle"]
        >>> VehicleParameters.from_section(Section(data, "vehicle")).hull
        ((0.0, 0.0, -0.01), (0.457, 0.575, 0.254))
        """
        return tuple(self.center_of_buoyancy), (self.length, self.width, self.height)


def _damping_matrix(values):
    """`vehicle.linear_damping` as 36 numbers row-major: 6 are the diagonal Xu, Yv, Zw, Kp, Mq, Nr."""
    return tuple(np.diag(values).ravel().tolist()) if len(values) == 6 else tuple(values)


class Vehicle:
    """M, C(nu), D(nu), g(eta) of one vehicle; all in NED/FRD.

    Parameters
    ----------
    params : VehicleParameters
        The vehicle's physical parameters.

    Attributes
    ----------
    params : VehicleParameters
        The parameters the matrices were built from.
    mass_rigid_body : ndarray, shape (6, 6)
        M_RB = [[m I3, -m S(r_g)], [m S(r_g), I_o]] about the body origin [kg, kg m, kg m^2].
    mass_added : ndarray, shape (6, 6)
        M_A: minus the added-mass derivatives (Fossen), or the derivatives as they are
        (`added_mass_sign: authors_code`) [kg, kg m, kg m^2].
    mass : ndarray, shape (6, 6)
        M = M_RB + M_A [kg, kg m, kg m^2].
    mass_inv : ndarray, shape (6, 6)
        M^-1.
    smallest_mass_eigenvalue : float
        The smallest eigenvalue of M's symmetric part (M + M^T) / 2; > 0 unless the authors' signs
        are used.
    authors_added_mass, heave_sin_phi, roll_damping_q : bool
        Which of the authors' switches are on (module docstring).
    linear_damping : ndarray, shape (6, 6)
        D_L = -[linear damping derivatives] [kg/s, kg m/s, kg m^2/s]; zeros for the Naminow-D.
    symmetric : bool
        True when M and M^-1 have only the entries of a port-starboard and top-bottom symmetric hull
        (surge and roll alone, sway with yaw, heave with pitch).
    fast_path : bool
        True when the scalar `state_derivative` describes the vehicle: `symmetric`, and no linear damping
        (the damping is the quadratic derivatives' alone). Chosen from the data, not the vehicle's name.
    state_derivative : callable or None
        For a `fast_path` vehicle, the plant's scalar hot path
        state_derivative(phi, theta, psi, u, v, w, p, q, r, force) -> [eta_dot; nu_dot], a list of 12
        floats; None otherwise (the general path: `kinematics` and `acceleration`).
    fast_path_coefficients : ndarray, shape (36,) or None
        For a `fast_path` vehicle, `symmetric_coefficients`: the numbers `state_derivative` binds, which
        the machine code of `integrate_sample` (compiled_rk4) reads; None otherwise.

    Raises
    ------
    ImplausibleParameters
        When M_A, and with it M = M_RB + M_A, is not symmetric (Fossen 2021, Ch. 6: M_A = M_A^T for a
        body in an ideal fluid, and the Coriolis parametrisation of `coriolis` needs it), or M is not
        positive definite (Fossen 2021, Ch. 6; the paper's eq. (2) assumes it). The authors' signs
        (`added_mass_sign: authors_code`) are the labelled exception to the second: an indefinite M is
        kept (and reported in `smallest_mass_eigenvalue`).

    Examples
    --------
    >>> from dataclasses import replace
    >>> from auv_msgs_py.core.params import load_parameter_file
    >>> params = VehicleParameters.from_section(Section(load_parameter_file(vehicle_file())["vehicle"], "vehicle"))
    >>> vehicle = Vehicle(params)
    >>> vehicle.smallest_mass_eigenvalue > 0, vehicle.symmetric
    (True, True)
    >>> eta, nu = np.array([0.0, 0.0, 2.0, 0.1, 0.05, 0.3]), np.array([0.8, 0.1, 0.0, 0.2, 0.0, 0.1])
    >>> abs(float(nu @ vehicle.coriolis(nu) @ nu)) < 1e-9          # C(nu) does no work
    True
    >>> float(nu @ vehicle.damping(nu) @ nu) > 0                    # D(nu) dissipates
    True
    >>> np.allclose(vehicle.chi(eta, nu), vehicle.coriolis(nu) @ nu + vehicle.damping(nu) @ nu + vehicle.restoring(eta))
    True
    >>> force = np.array([100.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    >>> np.allclose(vehicle.state_derivative(*eta[3:], *nu, force)[6:], vehicle.acceleration(eta, nu, force))
    True

    The published inertias about the origin leave M_RB indefinite; about the CG it is positive definite:

    >>> float(np.linalg.eigvalsh(vehicle.mass_rigid_body)[0]) < 0
    True
    >>> float(np.linalg.eigvalsh(Vehicle(replace(params, inertia_about="center_of_gravity")).mass_rigid_body)[0]) > 0
    True
    """

    def __init__(self, params: VehicleParameters):
        self.params = params
        m = params.mass
        r_g = np.array(params.center_of_gravity)
        inertia = np.diag(params.inertia)
        if any(params.inertia_products):
            ixy, ixz, iyz = params.inertia_products
            inertia = inertia - np.array([[0.0, ixy, ixz], [ixy, 0.0, iyz], [ixz, iyz, 0.0]])
        if params.inertia_about == CENTER_OF_GRAVITY:
            # The parallel-axis theorem, I_o = I_c - m S(r_g)^2, with -S(r)^2 = r'r I3 - r r' (symmetric bit for bit).
            inertia = inertia + m * (r_g @ r_g * np.eye(3) - np.outer(r_g, r_g))
        self.mass_rigid_body = np.block([
            [m * np.eye(3), -m * skew(r_g)],
            [m * skew(r_g), inertia],
        ])
        a = params.added_mass
        self.authors_added_mass = params.added_mass_sign == AUTHORS_CODE
        added = np.array([
            [a["Xud"], 0, 0, 0, 0, 0],
            [0, a["Yvd"], 0, 0, 0, a["Yrd"]],
            [0, 0, a["Zwd"], 0, a["Zqd"], 0],
            [0, 0, 0, a["Kpd"], 0, 0],
            [0, 0, a["Mwd"], 0, a["Mqd"], 0],
            [0, a["Nvd"], 0, 0, 0, a["Nrd"]],
        ], dtype=float)
        if any(params.added_mass_matrix):
            added = added + np.reshape(params.added_mass_matrix, (6, 6))
        asymmetry = np.abs(added - added.T)
        if np.max(asymmetry) > SYMMETRY_TOLERANCE * max(1.0, float(np.max(np.abs(added)))):
            row, column = (int(i) for i in np.unravel_index(np.argmax(asymmetry), asymmetry.shape))
            raise ImplausibleParameters(
                f"vehicle: M = M_RB + M_A is not symmetric: the added-mass derivatives (vehicle.added_mass and "
                f"vehicle.added_mass_matrix) have {added[row, column]:.6g} at ({row + 1}, {column + 1}) but "
                f"{added[column, row]:.6g} at ({column + 1}, {row + 1})")
        # Fossen: M_A = -[derivatives]; the authors' code adds the derivatives as they are.
        self.mass_added = added if self.authors_added_mass else -added
        self.mass = self.mass_rigid_body + self.mass_added
        smallest = float(np.min(np.linalg.eigvalsh(0.5 * (self.mass + self.mass.T))))
        self.smallest_mass_eigenvalue = smallest
        if not smallest > 0.0 and not self.authors_added_mass:
            # Fossen (2021) Ch. 6: M = M_RB + M_A > 0 for a body moving in a fluid; the paper's eq. (2) assumes it.
            raise ImplausibleParameters(
                f"vehicle: M = M_RB + M_A is not positive definite (smallest eigenvalue {smallest:.4g}): "
                "check vehicle.inertia_kgm2, vehicle.center_of_gravity_m and vehicle.added_mass (vehicle."
                "inertia_about: origin takes the inertias about the body origin, where M_RB > 0 needs them above "
                "m (r_g' r_g I3 - r_g r_g'); center_of_gravity takes them about the CG, where M_RB > 0 always)")
        # The authors' signs are the labelled exception: an indefinite M is kept (and reported).
        self.mass_inv = np.linalg.inv(self.mass)
        d = params.damping
        self._damping_diag = -np.array([d["Xuu"], d["Yvv"], d["Zww"], d["Kpp"], d["Mqq"], d["Nrr"]])
        self._damping_cross = -np.array([d["Yrr"], d["Zqq"], d["Mww"], d["Nvv"]])
        r_b = np.array(params.center_of_buoyancy)
        self._net_weight = params.weight - params.buoyancy
        self._restoring_moment_arm = params.weight * r_g - params.buoyancy * r_b
        self.heave_sin_phi = params.heave_restoring == AUTHORS_CODE     # the code's gk(3): sin(phi)
        self.roll_damping_q = params.roll_damping == AUTHORS_CODE       # the code's Dk(4,4): Kpp |q|
        self.linear_damping = -np.reshape(params.linear_damping, (6, 6))
        self._has_linear_damping = bool(np.any(self.linear_damping))
        self.symmetric = not (np.any(self.mass[~_SYMMETRIC_PATTERN]) or np.any(self.mass_inv[~_SYMMETRIC_PATTERN]))
        self.fast_path = self.symmetric and not self._has_linear_damping
        self.state_derivative = _symmetric_derivative(self) if self.fast_path else None
        self.fast_path_coefficients = np.array(symmetric_coefficients(self)) if self.fast_path else None
        # chi's coefficients as Python floats, read once: (the damping diagonal, the damping cross terms, W - B,
        # the restoring moment arm)
        self._chi_floats = (tuple(self._damping_diag.tolist()), tuple(self._damping_cross.tolist()),
                            float(self._net_weight), tuple(self._restoring_moment_arm.tolist()))

    def coriolis(self, nu):
        """C(nu) = C_RB(nu) + C_A(nu) of the paper's eq. (2), skew-symmetric (Fossen 2021, Ch. 3 and 6).

        Built from M's 3x3 blocks: C = [[0, -S(M11 nu1 + M12 nu2)], [-S(M11 nu1 + M12 nu2),
        -S(M21 nu1 + M22 nu2)]], so that nu^T C(nu) nu = 0.

        Parameters
        ----------
        nu : ndarray, shape (6,)
            Body velocity [u v w p q r], FRD [m/s, rad/s].

        Returns
        -------
        ndarray, shape (6, 6)
            [kg m/s, kg m^2/s]: C(nu) nu is in [N, N m].
        """
        m = self.mass
        a1 = m[:3, :3] @ nu[:3] + m[:3, 3:] @ nu[3:]
        a2 = m[3:, :3] @ nu[:3] + m[3:, 3:] @ nu[3:]
        s1, s2 = skew(a1), skew(a2)
        return np.block([[np.zeros((3, 3)), -s1], [-s1, -s2]])

    def damping(self, nu):
        """D(nu) = D_L + D_n(nu) of the paper's eq. (2): linear damping where the vehicle has it, and
        quadratic damping (Fossen 2021, Ch. 6) with the sway-yaw and heave-pitch cross terms of the
        published derivatives (DESIGN section 4).

        Parameters
        ----------
        nu : array_like, shape (6,)
            Body velocity [u v w p q r], FRD [m/s, rad/s].

        Returns
        -------
        ndarray, shape (6, 6)
            [kg/s, kg m^2/s]: D(nu) nu is in [N, N m] and dissipates, nu^T D(nu) nu >= 0 for this
            vehicle. Each entry is a derivative (sign flipped) times the magnitude of one velocity;
            with `roll_damping: authors_code` the roll entry is -Kpp abs(q), not -Kpp abs(p).
        """
        speed = np.abs(nu)
        u, v, w, p, q, r = speed
        dia = self._damping_diag
        yrr, zqq, mww, nvv = self._damping_cross
        mat = np.zeros((6, 6))
        mat[0, 0] = dia[0] * u
        mat[1, 1], mat[1, 5] = dia[1] * v, yrr * r
        mat[2, 2], mat[2, 4] = dia[2] * w, zqq * q
        mat[3, 3] = dia[3] * (q if self.roll_damping_q else p)
        mat[4, 2], mat[4, 4] = mww * w, dia[4] * q
        mat[5, 1], mat[5, 5] = nvv * v, dia[5] * r
        return mat + self.linear_damping if self._has_linear_damping else mat

    def restoring(self, eta):
        """g(eta) of the paper's eq. (2): restoring forces and moments of weight W at r_g and
        buoyancy B at r_b for a submerged body (Fossen 2021, Ch. 4).

        Parameters
        ----------
        eta : array_like, shape (6,)
            Pose, NED position [m] and ZYX angles [rad] (only phi and theta matter).

        Returns
        -------
        ndarray, shape (6,)
            g(eta), FRD [N, N m]; with `heave_restoring: authors_code` the heave row has sin(phi) in
            place of cos(phi).
        """
        phi, theta = eta[3], eta[4]
        cphi, sphi, cth, sth = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta)
        wb = self._net_weight
        xa, ya, za = self._restoring_moment_arm
        return np.array([
            wb * sth,
            -wb * cth * sphi,
            -wb * cth * (sphi if self.heave_sin_phi else cphi),
            -ya * cth * cphi + za * cth * sphi,
            za * sth + xa * cth * cphi,
            -xa * cth * sphi - ya * sth,
        ])

    def chi(self, eta, nu):
        """chi = C(nu) nu + D(nu) nu + g(eta): the force that holds the velocity.

        Evaluated without forming C and D (once a sample in each controller, and through
        `acceleration` four times per RK4 step in the plant of a vehicle off the `fast_path`;
        a fast-path one's plant uses the scalar `state_derivative`):
        C(nu) nu = [nu2 x a1; nu1 x a1 + nu2 x a2] with a = M nu, for any symmetric M (Fossen 2021,
        Theorem 3.2 for C_RB from M_RB and its use for C_A from M_A in Ch. 6; their sum is C(nu) of
        M = M_RB + M_A); D_n(nu) nu and g(eta) term by term; D_L nu where the vehicle has linear damping.

        Parameters
        ----------
        eta : ndarray, shape (6,)
            Pose, NED position [m] and ZYX angles [rad] (only phi and theta matter).
        nu : ndarray, shape (6,)
            Body velocity [u v w p q r], FRD [m/s, rad/s] (an ndarray: the code calls its tolist()).

        Returns
        -------
        ndarray, shape (6,)
            chi(eta, nu), FRD [N, N m].
        """
        a1x, a1y, a1z, a2x, a2y, a2z = self.mass.dot(nu).tolist()     # M @ nu (ndarray.dot: @'s BLAS product)
        u, v, w, p, q, r = nu.tolist()
        (du, dv, dw, dp, dq, dr), (yrr, zqq, mww, nvv), wb, (xa, ya, za) = self._chi_floats
        cphi, sphi = math.cos(eta[3]), math.sin(eta[3])
        cth, sth = math.cos(eta[4]), math.sin(eta[4])
        heave = sphi if self.heave_sin_phi else cphi
        roll_rate = abs(q) if self.roll_damping_q else abs(p)
        # C(nu) nu + (D_n(nu) nu + g(eta)), row by row: the one addition the two rows' arrays were summed with
        force = np.array([
            (q * a1z - r * a1y) + (du * abs(u) * u + wb * sth),
            (r * a1x - p * a1z) + (dv * abs(v) * v + yrr * abs(r) * r - wb * cth * sphi),
            (p * a1y - q * a1x) + (dw * abs(w) * w + zqq * abs(q) * q - wb * cth * heave),
            (v * a1z - w * a1y + q * a2z - r * a2y) + (dp * roll_rate * p - ya * cth * cphi + za * cth * sphi),
            (w * a1x - u * a1z + r * a2x - p * a2z) + (mww * abs(w) * w + dq * abs(q) * q + za * sth + xa * cth * cphi),
            (u * a1y - v * a1x + p * a2y - q * a2x) + (nvv * abs(v) * v + dr * abs(r) * r - xa * cth * sphi - ya * sth),
        ])
        if self._has_linear_damping:
            force += self.linear_damping.dot(nu)
        return force

    def acceleration(self, eta, nu, force):
        """nu_dot = M^-1 (force - chi(eta, nu)): the paper's eq. (2) solved for the acceleration.

        Parameters
        ----------
        eta : ndarray, shape (6,)
            Pose, NED position [m] and ZYX angles [rad].
        nu : ndarray, shape (6,)
            Body velocity, FRD [m/s, rad/s].
        force : array_like, shape (6,)
            Total generalised force, control plus disturbance, FRD [N, N m].

        Returns
        -------
        ndarray, shape (6,)
            nu_dot, FRD [m/s^2, rad/s^2].
        """
        return self.mass_inv @ (force - self.chi(eta, nu))

    def kinetic_energy(self, nu):
        """T = 0.5 nu^T M nu: the kinetic energy of body and added mass.

        Parameters
        ----------
        nu : ndarray, shape (6,)
            Body velocity, FRD [m/s, rad/s].

        Returns
        -------
        float
            T [J]; negative for some nu when M is indefinite (`added_mass_sign: authors_code`).
        """
        return 0.5 * nu @ self.mass @ nu

    def potential_energy(self, eta):
        """V(eta) with g(eta) = J(eta)^T grad V: weight and buoyancy at their points.

        Parameters
        ----------
        eta : array_like, shape (6,)
            Pose, NED position [m] and ZYX angles [rad] (z, phi and theta matter).

        Returns
        -------
        float
            V = -(W - B) z - [-sin(theta), cos(theta) sin(phi), cos(theta) cos(phi)] (W r_g - B r_b) [J],
            defined up to a constant (V is not 0 at eta = 0).
        """
        phi, theta = eta[3], eta[4]
        third_row = np.array([-np.sin(theta), np.cos(theta) * np.sin(phi), np.cos(theta) * np.cos(phi)])
        return -self._net_weight * eta[2] - third_row @ self._restoring_moment_arm


def symmetric_coefficients(vehicle):
    """The numbers `Vehicle.state_derivative` of a symmetric vehicle is written with, in its order:
    what the Python closure binds and what the compiled RK4 (`compiled_rk4.integrate`) reads.

    Parameters
    ----------
    vehicle : Vehicle
        A `symmetric` vehicle (the pattern below is all of its M and M^-1).

    Returns
    -------
    tuple of 36 float
        M's entries on the symmetric pattern (M[0,0], M[1,1], M[1,5], M[2,2], M[2,4], M[3,3], M[4,2],
        M[4,4], M[5,1], M[5,5]) [kg, kg m, kg m^2], then M^-1's on the same pattern; the quadratic damping
        derivatives with their sign flipped, -(Xuu, Yvv, Zww, Kpp, Mqq, Nrr) and -(Yrr, Zqq, Mww, Nvv);
        W - B [N] and W r_g - B r_b (FRD [N m]); then 1.0 or 0.0 for `heave_sin_phi` and `roll_damping_q`.

    Examples
    --------
    >>> from auv_msgs_py.core.params import load_parameter_file
    >>> params = VehicleParameters.from_section(Section(load_parameter_file(vehicle_file())["vehicle"], "vehicle"))
    >>> coefficients = symmetric_coefficients(Vehicle(params))
    >>> len(coefficients), coefficients[30] == params.weight - params.buoyancy, coefficients[34:]
    (36, True, (0.0, 0.0))
    """
    pattern = list(zip(*np.nonzero(_SYMMETRIC_PATTERN)))
    m, mi = vehicle.mass.tolist(), vehicle.mass_inv.tolist()
    return (*(m[i][j] for i, j in pattern), *(mi[i][j] for i, j in pattern), *vehicle._damping_diag.tolist(),
            *vehicle._damping_cross.tolist(), vehicle._net_weight, *vehicle._restoring_moment_arm.tolist(),
            float(vehicle.heave_sin_phi), float(vehicle.roll_damping_q))


def _symmetric_derivative(vehicle):
    """`Vehicle.state_derivative` of a symmetric vehicle, its constants (symmetric_coefficients) bound as
    closure cells."""
    (m00, m11, m15, m22, m24, m33, m42, m44, m51, m55, i00, i11, i15, i22, i24, i33, i42, i44, i51, i55,
     du, dv, dw, dp, dq, dr, yrr, zqq, mww, nvv, wb, xa, ya, za,
     heave_flag, roll_flag) = symmetric_coefficients(vehicle)
    cos, sin = math.cos, math.sin
    heave_sin_phi, roll_damping_q = heave_flag != 0.0, roll_flag != 0.0

    def state_derivative(phi, theta, psi, u, v, w, p, q, r, force):
        """[eta_dot; nu_dot] = [J(eta) nu; M^-1 (force - chi(eta, nu))] (Fossen's model, DESIGN 4).

        The plant's hot path (32 calls per 0.1 s sample): scalar code on floats, no array.
        Each term is computed as `frames.kinematics` and `Vehicle.acceleration` compute it
        (the same products in the same order; the structural zeros of M and M^-1, skipped
        here, add nothing), so the result equals theirs up to the order numpy sums a
        6-vector product in (on this project's machines: in order, so bit for bit).

        Parameters
        ----------
        phi, theta, psi : float
            ZYX Euler angles [rad] (the derivative does not depend on the position).
        u, v, w, p, q, r : float
            FRD body velocity [m/s, rad/s].
        force : sequence of 6 float
            Total external generalised force, FRD [N, N m].

        Returns
        -------
        list of 12 float
            eta_dot (NED [m/s], Euler rates [rad/s]) then nu_dot (FRD [m/s^2, rad/s^2]).
        """
        cphi, sphi = cos(phi), sin(phi)
        cth, sth = cos(theta), sin(theta)
        cpsi, spsi = cos(psi), sin(psi)
        heave = sphi if heave_sin_phi else cphi             # the authors' gk(3) or Fossen's
        roll_rate = abs(q) if roll_damping_q else abs(p)    # the authors' Kpp |q| or Fossen's |p|
        a1x, a1y, a1z = m00 * u, m11 * v + m15 * r, m22 * w + m24 * q
        a2x, a2y, a2z = m33 * p, m42 * w + m44 * q, m51 * v + m55 * r
        d0 = force[0] - ((q * a1z - r * a1y) + (du * abs(u) * u + wb * sth))
        d1 = force[1] - ((r * a1x - p * a1z) + (dv * abs(v) * v + yrr * abs(r) * r - wb * cth * sphi))
        d2 = force[2] - ((p * a1y - q * a1x) + (dw * abs(w) * w + zqq * abs(q) * q - wb * cth * heave))
        d3 = force[3] - ((v * a1z - w * a1y + q * a2z - r * a2y)
                         + (dp * roll_rate * p - ya * cth * cphi + za * cth * sphi))
        d4 = force[4] - ((w * a1x - u * a1z + r * a2x - p * a2z)
                         + (mww * abs(w) * w + dq * abs(q) * q + za * sth + xa * cth * cphi))
        d5 = force[5] - ((u * a1y - v * a1x + p * a2y - q * a2x)
                         + (nvv * abs(v) * v + dr * abs(r) * r - xa * cth * sphi - ya * sth))
        euler = sphi * q + cphi * r
        return [
            cpsi * cth * u + (-spsi * cphi + cpsi * sth * sphi) * v + (spsi * sphi + cpsi * cphi * sth) * w,
            spsi * cth * u + (cpsi * cphi + sphi * sth * spsi) * v + (-cpsi * sphi + sth * spsi * cphi) * w,
            -sth * u + cth * sphi * v + cth * cphi * w,
            p + euler * sth / cth,
            cphi * q - sphi * r,
            euler / cth,
            i00 * d0, i11 * d1 + i15 * d5, i22 * d2 + i24 * d4, i33 * d3, i42 * d2 + i44 * d4, i51 * d1 + i55 * d5,
        ]

    return state_derivative


def integrate_sample(vehicle, state, force, h, substeps, trace=None):
    """`substeps` classical RK4 steps of length h [s] of Fossen's equations of motion under `force` held
    (zero-order hold): eta' = J(eta) nu, M nu' + C(nu) nu + D(nu) nu + g(eta) = force.

    One integrator for the plant (auv_sim.simulator.plant) and the latency-aware controller's prediction
    (auv_mpc.core.latency), so that the model predicts exactly as the plant integrates. A `fast_path`
    vehicle steps in scalar code (`Vehicle.state_derivative`; its stages skip the positions, on which the
    derivative does not depend), any other in the general matrix forms (`kinematics`,
    `Vehicle.acceleration`), the same operations in the same order. The scalar code runs as machine code
    where numba is installed (compiled_rk4, loaded as compiled_integration says), the same operations
    again, so the same state bit for bit; a sample whose state it leaves non-finite is integrated again
    in Python. A state that stops being finite is returned as it is (NaN where a math function refused
    it): the caller says what that means.

    Parameters
    ----------
    vehicle : Vehicle
        The model.
    state : ndarray, shape (12,)
        [eta; nu]: NED position [m], ZYX angles [rad], body velocity FRD [m/s, rad/s] (relative to the
        water, where the caller takes a current out).
    force : ndarray, shape (6,)
        The generalised force held over the steps, FRD [N, N m].
    h : float
        The RK4 step [s].
    substeps : int
        How many steps.
    trace : list, optional
        Appended (state, derivative) after each step: the derivative at a step's end is the next
        step's first stage, and one evaluation more after the last.

    Returns
    -------
    ndarray, shape (12,)

    Examples
    --------
    One sample (Ts = 0.1 s, 8 steps) of the Naminow-D pushed ahead by 100 N: it gains surge, and the
    scalar and the matrix paths agree:

    >>> from auv_msgs_py.core.params import load_parameter_file
    >>> params = VehicleParameters.from_section(Section(load_parameter_file(vehicle_file())["vehicle"], "vehicle"))
    >>> vehicle, push = Vehicle(params), np.array([100.0, 0, 0, 0, 0, 0])
    >>> state = integrate_sample(vehicle, np.zeros(12), push, 0.0125, 8)
    >>> bool(state[6] > 0), bool(np.all(np.isfinite(state)))
    (True, True)
    """
    if vehicle.fast_path:
        code = COMPILED.current()
        if code is not None:
            compiled = integrate_compiled(code, vehicle.fast_path_coefficients, state, force, h, substeps, trace)
            if compiled is not None:
                return compiled
        try:
            return _rk4_scalar(vehicle.state_derivative, state.tolist(), force.tolist(), h, substeps, trace)
        except (OverflowError, ValueError, ZeroDivisionError):   # math.cos(inf), cos(theta) = 0
            return np.full(12, np.nan)

    def derivative(x):
        return np.concatenate([kinematics(x[:6], x[6:]), vehicle.acceleration(x[:6], x[6:], force)])
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):     # the caller checks finiteness
        for index in range(substeps):
            k1 = derivative(state)
            if trace is not None and index > 0:
                trace.append((state, k1))
            k2 = derivative(state + 0.5 * h * k1)
            k3 = derivative(state + 0.5 * h * k2)
            k4 = derivative(state + h * k3)
            state = state + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        if trace is not None:
            trace.append((state, derivative(state)))
    return state


def integrate_samples(vehicle, eta, nu, forces, h, substeps, added=None):
    """`integrate_sample` sample after sample, each under its own force held, phi and psi wrapped to
    [-pi, pi) after each: a model's prediction over the inputs applied (auv_mpc.core.latency, in
    still water).

    A `fast_path` vehicle's samples run in one call of machine code where numba is installed
    (compiled_rk4.integrate_samples, the same operations: the same state bit for bit).

    Parameters
    ----------
    vehicle : Vehicle
        The model.
    eta : ndarray, shape (6,)
        The pose at the first sample's start: NED position [m], ZYX angles [rad].
    nu : ndarray, shape (6,)
        The body velocity there, FRD [m/s, rad/s]: the state [eta; nu] in the two parts a controller
        holds (the machine code reads them as they are).
    forces : sequence of ndarray, shape (6,) each
        The generalised force held over each sample, FRD [N, N m]; at least one.
    added : ndarray, shape (6,), optional
        A force held over every sample besides its own (the prediction's d_hat), FRD [N, N m]: each
        sample's force is forces[j] + added, one addition as numpy's.
    h : float
        The RK4 step [s].
    substeps : int
        RK4 steps per sample.

    Returns
    -------
    ndarray, shape (12,)
        The state after the last sample, phi and psi wrapped; all NaN when a sample's state is not
        finite.

    Examples
    --------
    Two samples of the Naminow-D pushed ahead by 100 N are one sample and then another:

    >>> from auv_msgs_py.core.params import load_parameter_file
    >>> params = VehicleParameters.from_section(Section(load_parameter_file(vehicle_file())["vehicle"], "vehicle"))
    >>> vehicle, push = Vehicle(params), np.array([100.0, 0, 0, 0, 0, 0])
    >>> one = integrate_samples(vehicle, np.zeros(6), np.zeros(6), [push], 0.0125, 8)
    >>> bool(np.array_equal(integrate_samples(vehicle, np.zeros(6), np.zeros(6), [push, push], 0.0125, 8),
    ...                     integrate_samples(vehicle, one[:6], one[6:], [push], 0.0125, 8)))
    True
    """
    code = COMPILED.current() if vehicle.fast_path else None
    if code is not None:
        compiled = integrate_samples_compiled(code, vehicle.fast_path_coefficients, eta, nu, forces, h, substeps,
                                              added)
        return np.full(12, np.nan) if compiled is None else compiled
    state = np.concatenate((eta, nu))
    for force in forces:
        state = integrate_sample(vehicle, state, force if added is None else force + added, h, substeps)
        if not np.all(np.isfinite(state)):
            return np.full(12, np.nan)
        state[3] = wrap_angle(state[3])
        state[5] = wrap_angle(state[5])
    return state


def _rk4_scalar(f, x, force, h, substeps, trace):
    """integrate_sample's scalar path: floats, no arrays (the derivative f skips the positions)."""
    half, sixth = 0.5 * h, h / 6.0
    for index in range(substeps):
        _, _, _, phi, th, ps, u, v, w, p, q, r = x
        k1 = f(phi, th, ps, u, v, w, p, q, r, force)
        if trace is not None and index > 0:
            trace.append((x, k1))
        _, _, _, a3, a4, a5, a6, a7, a8, a9, a10, a11 = k1
        k2 = f(phi + half * a3, th + half * a4, ps + half * a5, u + half * a6, v + half * a7,
               w + half * a8, p + half * a9, q + half * a10, r + half * a11, force)
        _, _, _, a3, a4, a5, a6, a7, a8, a9, a10, a11 = k2
        k3 = f(phi + half * a3, th + half * a4, ps + half * a5, u + half * a6, v + half * a7,
               w + half * a8, p + half * a9, q + half * a10, r + half * a11, force)
        _, _, _, a3, a4, a5, a6, a7, a8, a9, a10, a11 = k3
        k4 = f(phi + h * a3, th + h * a4, ps + h * a5, u + h * a6, v + h * a7,
               w + h * a8, p + h * a9, q + h * a10, r + h * a11, force)
        x = [a + sixth * (b1 + 2.0 * b2 + 2.0 * b3 + b4) for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4)]
    if trace is not None:
        trace.append((x, f(*x[3:], force)))
    return np.array(x)

