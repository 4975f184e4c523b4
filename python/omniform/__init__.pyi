# Type stubs of the omniform package (SI units: metres, radians, seconds).
from os import PathLike
from typing import Any, Dict, Iterator, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

_Path = Union[str, "PathLike[str]"]
_FormationLike = Union["Formation", "Result", _Path]
_Gains = Union[float, Sequence[float]]

__version__: str
DEFAULT_SEED: int
"""Default seed of every random choice."""
WHEEL_RADIUS: float
"""Omni-wheel radius R, m (paper Table I: 0.028)."""
MODULE_DIAMETER: float
"""Docked center-to-center distance d, m (0.1)."""
MAX_LINEAR_SPEED: float
"""A module's top linear speed v_max, m/s (0.073)."""

class OmniformError(ValueError):
    """Base of omniform's errors: bad input, with the file and field named."""

class FormationError(OmniformError):
    """A formation or result could not be read or is invalid (file and field named)."""

class SimulationError(OmniformError):
    """A simulation cannot run: no headings, rank-deficient M, or a setting out of range."""

class SweepError(OmniformError):
    """A sweep cannot start: an input is neither a file, a directory nor a family spec."""

class Formation:
    """A validated formation of n >= 3 docked modules (positions in m, headings in rad)."""

    @staticmethod
    def load(path: _Path) -> Formation:
        """Reads and validates a formation or result file (JSON, schema v1)."""
    @staticmethod
    def from_dict(d: Dict[str, Any], name: str = "formation") -> Formation:
        """Validates a formation given as a dict in the file schema."""
    @staticmethod
    def from_positions(
        xy: npt.ArrayLike,
        wheel_radius: float = 0.028,
        *,
        name: str = "formation",
        module_diameter: float = 0.1,
    ) -> Formation:
        """A formation from module centers xy ((n, 2), m); docks inferred from contact distance."""
    def to_dict(self) -> Dict[str, Any]:
        """The formation in the file schema (a result file's dict when optimized)."""
    def to_json(self) -> str:
        """The formation file's JSON text."""
    def save(self, path: _Path) -> None:
        """Writes the formation file (atomically)."""
    def with_headings(self, headings: Sequence[float]) -> Formation:
        """A copy with the given wheel headings (n values, rad)."""
    @property
    def positions(self) -> npt.NDArray[np.float64]:
        """Module centers r_i in the structure frame, (n, 2), m."""
    @property
    def docks(self) -> List[Tuple[int, int]]:
        """Docks as pairs of module indices (i < j)."""
    @property
    def ids(self) -> List[str]:
        """Module ids in file order."""
    @property
    def headings(self) -> Optional[npt.NDArray[np.float64]]:
        """Wheel headings (n,), rad, when every module has one."""
    @property
    def name(self) -> str: ...
    @property
    def wheel_radius(self) -> float:
        """Omni-wheel radius R, m."""
    @property
    def module_diameter(self) -> float:
        """Docked center distance d, m."""
    @property
    def source(self) -> str:
        """The file as given, `<dict>` or `<positions>`."""
    def __len__(self) -> int: ...

class Result:
    """Optimal headings of a formation; `to_dict()` equals the CLI's result file."""

    @property
    def headings(self) -> npt.NDArray[np.float64]:
        """Optimal headings (n,), rad, in [0, pi)."""
    @property
    def objective(self) -> float:
        """f = cond(M) + sigma_max(M)^2 (sigma in 1/m)."""
    @property
    def cond(self) -> float: ...
    @property
    def sigma_max(self) -> float:
        """Largest singular value of M, 1/m."""
    @property
    def sigma_min(self) -> float:
        """Smallest singular value of M, 1/m."""
    @property
    def rank(self) -> int: ...
    @property
    def lower_bound(self) -> float:
        """Certified lower bound on f."""
    @property
    def gap(self) -> float:
        """objective - lower_bound (0 proves global optimality)."""
    @property
    def dual_certified(self) -> bool: ...
    @property
    def certificate(self) -> Optional[Dict[str, Any]]:
        """The branch-and-bound certificate (status, lower_bound, gap, tolerance, nodes,
        elapsed_s), or None without certify=True."""
    @property
    def elapsed_s(self) -> float:
        """Wall-clock time of the optimization, s."""
    @property
    def formation(self) -> Formation:
        """The result formation (input with the optimal headings)."""
    @property
    def energy_check(self) -> Optional[Dict[str, Any]]:
        """The recorded energy check (None with energy_check="none")."""
    def to_dict(self) -> Dict[str, Any]:
        """The result file `omniform optimize` writes, as a dict."""
    def to_json(self) -> str:
        """The result file's text, as `omniform optimize --out` writes it."""
    def save(self, path: _Path) -> None:
        """Writes the result file (atomically)."""
    def export(
        self,
        format: str,
        path: Optional[_Path] = None,
        *,
        physics: Union[None, Dict[str, Any], _Path] = None,
        actuator: str = "velocity",
    ) -> str:
        """The structure as "mjcf" (MuJoCo) or "urdf" (ROS 2, Gazebo, Isaac Sim, PyBullet), as
        `omniform export` writes it; written to `path` (atomically) when given. `physics` sets the
        dynamic model's constants; `actuator` "velocity" (rad/s) or "motor" (V)."""

class Sweep(Iterator[Dict[str, Any]]):
    """Sweep rows in input order: name, n, objective, cond, sigma_max, sigma_min, lower_bound,
    gap, rank, headings (array, rad), evaluations, elapsed_s (s)."""

    def __iter__(self) -> Sweep: ...
    def __next__(self) -> Dict[str, Any]: ...
    def __len__(self) -> int: ...
    @property
    def failures(self) -> List[Dict[str, str]]:
        """Inputs that could not be loaded: {"source", "reason"}."""

def optimize(
    formation: _FormationLike,
    *,
    seed: int = ...,
    starts: int = 8,
    solver: str = "polish",
    threads: Optional[int] = None,
    energy_check: str = "quick",
    certify: bool = False,
    certify_tol: float = 1e-9,
    certify_limit: Optional[int] = None,
) -> Result:
    """Optimizes the wheel headings (solver: polish, both, nelder-mead or pso; energy_check: none,
    quick, full or dynamic); threads None or 0 uses every core, and the result is the same for
    any thread count. certify=True proves global optimality by branch and bound to relative
    tolerance certify_tol (at most certify_limit boxes, default 200,000): Result.certificate.
    GIL released."""

def check(
    formation: _FormationLike,
    headings: Optional[Sequence[float]] = None,
    max_cond: Optional[float] = None,
) -> Dict[str, Any]:
    """Full-rank check of M at headings (rad; default the formation's): the CLI's JSON row."""

def simulate(
    formation: _FormationLike,
    trajectory: str = "figure8",
    *,
    duration: Optional[float] = None,
    dt: Optional[float] = None,
    delay: Optional[float] = None,
    noise: Optional[float] = None,
    noise_psi: Optional[float] = None,
    seed: Optional[int] = None,
    saturation: Optional[bool] = None,
    max_wheel_speed: Optional[float] = None,
    offset: Optional[Sequence[float]] = None,
    kp: Optional[_Gains] = None,
    ki: Optional[_Gains] = None,
    payload: Optional[float] = None,
    model: str = "kinematic",
    physics: Optional[Union[Dict[str, Any], _Path]] = None,
) -> Dict[str, Any]:
    """The structure controller on a trajectory (s, m, rad, kg): {"report": the CLI's JSON
    report, "series": {column: array} with the CLI CSV's columns}."""

def sweep(
    specs_or_paths: Union[_Path, Sequence[_Path]],
    *,
    starts: int = 4,
    threads: Optional[int] = None,
    seed: int = ...,
    certify: bool = False,
    certify_tol: float = 1e-9,
    certify_limit: Optional[int] = None,
) -> Sweep:
    """Optimizes files, directories and family specs (e.g. "polyhex:n=3..8"); threads None or 0
    uses every core (rows never depend on it); Ctrl-C stops it. certify=True adds the row keys
    certified_lower_bound and status ("proven" or "open"; at most certify_limit boxes per
    formation, default 20,000)."""

def kinematic_matrix(
    positions: npt.ArrayLike, headings: npt.ArrayLike, wheel_radius: float = 0.028
) -> npt.NDArray[np.float64]:
    """M (1/m): (n, 3) for headings (n,), (k, n, 3) for a batch (k, n); positions (n, 2) m."""

def objective(
    positions: npt.ArrayLike, headings: npt.ArrayLike, wheel_radius: float = 0.028
) -> Union[float, npt.NDArray[np.float64]]:
    """f = cond(M) + sigma_max(M)^2: a float for (n,), an array (k,) for a batch (k, n)."""

def sweep_table(
    rows: Any,
) -> Dict[str, Union[npt.NDArray[Any], List[npt.NDArray[np.float64]]]]:
    """Sweep rows as columns (pandas-free)."""
