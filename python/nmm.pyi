"""nmm: generated kinematic controllers for nonholonomic mobile manipulators with steering wheels.

Every evaluation takes q as a 1-D array of ``nq`` numbers, or a 2-D (N, nq) batch, and returns
float64 arrays (a leading N axis for a batch); scalars (h, h_bounded) come back as floats for a
single q. u_m and u_p are 1-D (shared by the batch) or (N, ·).
"""

from os import PathLike
from typing import Any, Dict, List, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = npt.ArrayLike
Array = npt.NDArray[np.float64]

class ModelError(ValueError):
    """A model file, scenario or law that nmm refuses: the loader's one located line."""

class CheckError(AssertionError):
    """A derivative or rolling check that failed: the check's located message."""

class Model:
    """A robot model: built-in generated code, or a model file run by the interpreter."""

    @staticmethod
    def load(path: Union[str, PathLike[str]]) -> "Model":
        """Loads and derives a model file (URDF arms included); raises ModelError."""
    @staticmethod
    def builtin(name: str) -> "Model":
        """One of nmm's built-in models, compiled into the package."""
    @staticmethod
    def builtins() -> List[str]:
        """The names of the built-in models."""
    name: str
    file: str
    generated: bool
    nq: int
    nm: int
    np: int
    nphi: int
    mp: int
    nt: int
    nu: int
    configuration: List[str]
    inputs: List[str]
    task: List[str]
    configuration_units: List[str]
    input_units: List[str]
    task_units: List[str]
    rotation: Optional[int]
    params: Dict[str, float]
    def f(self, q: ArrayLike) -> Array:
        """t = f(q): (nt,) or (N, nt)."""
    def jm(self, q: ArrayLike) -> Array:
        """J_m = ∂f/∂q_m: (nt, nm)."""
    def jp(self, q: ArrayLike) -> Array:
        """J_p = ∂f/∂p: (nt, np)."""
    def gp(self, q: ArrayLike) -> Array:
        """G_p(q): (np, mp)."""
    def jbar(self, q: ArrayLike) -> Array:
        """J̄ = (J_m  J_p G_p): (nt, nm + mp)."""
    def dgp_dphi(self, q: ArrayLike) -> Array:
        """∂G_p/∂φ_i: (nphi, np, mp)."""
    def a(self, q: ArrayLike, u_p: ArrayLike) -> Array:
        """A(q, u_p) of t'' = A w + b: (nt, nu)."""
    def b(self, q: ArrayLike, u_m: ArrayLike, u_p: ArrayLike) -> Array:
        """b(q, u_m, u_p) of t'' = A w + b: (nt,)."""
    def h(self, q: ArrayLike) -> Union[float, Array]:
        """H = sqrt(det J̄ J̄ᵀ): a float, or (N,)."""
    def grad_h(self, q: ArrayLike) -> Array:
        """∇_q H: (nq,)."""
    def h_bounded(self, q: ArrayLike) -> Union[float, Array]:
        """The bounded manipulability H̃: a float, or (N,)."""
    def grad_h_bounded(self, q: ArrayLike) -> Array:
        """∇_q H̃: (nq,)."""
    def wheel_angles(self, q: ArrayLike, u_p: ArrayLike) -> Array:
        """Each wheel's orientation w.r.t. the body: (wheels,)."""
    def wheel_speeds(self, q: ArrayLike, u_p: ArrayLike) -> Array:
        """Each wheel's rolling speed: (wheels,)."""
    def wheel_info(self) -> Dict[str, Any]:
        """The base's wheels: wheels, kinds, gamma, castors, castor_angles, castor_geometry,
        delta_m, delta_s, has_rates, wheel_list."""
    def wheel_commands(
        self,
        q: ArrayLike,
        u_p: ArrayLike,
        u_phi: Optional[ArrayLike] = None,
        u_p_dot: Optional[ArrayLike] = None,
        psi: Optional[ArrayLike] = None,
    ) -> Dict[str, Any]:
        """Every motor's command: angles, speeds, rates (None without radii), steering_rates,
        castor_rates, castor_speeds, singularity; stacked for a batch."""
    def velocity_terms(self, q: ArrayLike) -> Dict[str, Any]:
        """Law (5)'s terms in one pass: f, jm, jpgp."""
    def gradient_terms(self, q: ArrayLike) -> Dict[str, Any]:
        """Law (8)'s terms: f, jm, jpgp, gp, h, grad_h."""
    def bounded_gradient_terms(self, q: ArrayLike) -> Dict[str, Any]:
        """Law (8)'s terms with H̃: f, jm, jpgp, gp, h_bounded, grad_h_bounded."""
    def acceleration_terms(self, q: ArrayLike, u_m: ArrayLike, u_p: ArrayLike) -> Dict[str, Any]:
        """Law (10)'s terms: f, jm, jpgp, a_phi, b."""
    def check(self, points: int = 500) -> List[Dict[str, Any]]:
        """Every check of `nmm check`; raises CheckError with its located message."""

class Command:
    """What one step of a law commands."""
    u: Array
    u_m: Array
    u_p: Array
    u_phi: Array
    task: Array
    error: Array
    failed: bool
    sigma_min: float
    filtered: bool
    saturated: int
    clamped: int
    scale: float

class Law:
    """One of the paper's laws on a model, stepped by hand."""
    def __init__(self, model: Model, spec: Dict[str, Any]) -> None:
        """A law from {"law": ..., "filter": ..., "limits": ...} in the scenario format."""
    @staticmethod
    def pseudoinverse(model: Model, gain: Union[float, Sequence[float]], filter: Optional[Dict[str, Any]] = None,
                      limits: Union[None, str, Dict[str, Any]] = None) -> "Law":
        """Law (5). filter=None is {"kind": "filtering", "epsilon": 0.2, "lambda_max": 0.2};
        limits=None is no limits ("none")."""
    @staticmethod
    def gradient(model: Model, gain: Union[float, Sequence[float]], alpha: float,
                 line_search: Optional[Dict[str, Any]] = None, bounded: bool = False,
                 filter: Optional[Dict[str, Any]] = None,
                 limits: Union[None, str, Dict[str, Any]] = None) -> "Law":
        """Law (8). filter=None is {"kind": "filtering", "epsilon": 0.2, "lambda_max": 0.2};
        limits=None is no limits ("none")."""
    @staticmethod
    def dynamic(model: Model, kp: Union[float, Sequence[float]], kd: Union[float, Sequence[float]],
                dm: Union[None, float, Sequence[float]] = None, dp: Union[None, float, Sequence[float]] = None,
                filter: Optional[Dict[str, Any]] = None,
                limits: Union[None, str, Dict[str, Any]] = None) -> "Law":
        """Law (10)+(11). dm=None and dp=None are 1 (D_m = I, D_p = I); filter=None is
        {"kind": "filtering", "epsilon": 0.2, "lambda_max": 0.2}; limits=None is no limits."""
    def step(self, q: ArrayLike, t: ArrayLike, t_dot: Optional[ArrayLike] = None,
             t_ddot: Optional[ArrayLike] = None, dt: float = 0.001) -> Command:
        """One control period at the measured q towards t_d."""

class Run:
    """A finished run."""
    log: Dict[str, Array]
    summary: Dict[str, Any]

def run(scenario: Union[str, PathLike[str], Dict[str, Any]]) -> Run:
    """Runs a scenario file or dict as `nmm run` does, writing nothing."""
