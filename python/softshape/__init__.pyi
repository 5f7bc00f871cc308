# Type hints of the softshape Python module. Units: SI; q = (Δx [rad], Δy [rad], δL [m]) per
# segment; arrays are numpy float64.
from typing import Any, Dict, List, Optional, Tuple, Union

import numpy as np
import numpy.typing as npt

Array = npt.NDArray[np.float64]

class Error(RuntimeError): ...

def version() -> str: ...
def git_hash() -> str: ...
def builtin_robots() -> List[str]: ...
def builtin_experiments() -> List[str]: ...

class Robot:
    def __init__(self, name_or_path: str) -> None: ...
    @property
    def name(self) -> str: ...
    @property
    def nq(self) -> int: ...
    @property
    def coordinates(self) -> List[str]: ...
    @property
    def actuated_indices(self) -> List[int]: ...
    @property
    def unactuated_indices(self) -> List[int]: ...
    @property
    def stiffness(self) -> Array: ...  # (nq,) [N·m/rad | N/m]
    @property
    def damping(self) -> Array: ...  # (nq,) [N·m·s/rad | N·s/m]
    def mass_matrix(self, q: npt.ArrayLike) -> Array: ...  # (nq, nq)
    def coriolis(self, q: npt.ArrayLike, qdot: npt.ArrayLike) -> Array: ...  # (nq, nq)
    def gravity(self, q: npt.ArrayLike) -> Array: ...  # (nq,)
    def energies(self, q: npt.ArrayLike, qdot: npt.ArrayLike) -> Dict[str, float]: ...  # [J]
    def forward_dynamics(self, q: npt.ArrayLike, qdot: npt.ArrayLike,
                         tau: npt.ArrayLike) -> Array: ...  # q̈ (nq,)
    def inverse_dynamics(self, q: npt.ArrayLike, qdot: npt.ArrayLike,
                         qddot: npt.ArrayLike) -> Array: ...  # τ (nq,)
    # {"dtau_dq", "dtau_dqdot", "dtau_dqddot"}: exact, (nq, nq) each
    def inverse_dynamics_derivatives(self, q: npt.ArrayLike, qdot: npt.ArrayLike,
                                     qddot: npt.ArrayLike) -> Dict[str, Array]: ...
    # {"dqddot_dq", "dqddot_dqdot"}: exact, (nq, nq) each
    def forward_dynamics_jacobians(self, q: npt.ArrayLike, qdot: npt.ArrayLike,
                                   tau: npt.ArrayLike) -> Dict[str, Array]: ...
    def backbone(self, q: npt.ArrayLike, points_per_segment: int = 10) -> Array: ...  # (N, 3) [m]
    def frame_pose(self, q: npt.ArrayLike, segment: int,
                   sigma: float = 1.0) -> Tuple[Array, Array]: ...  # ((3,) [m], (3, 3))
    def frame_jacobian(self, q: npt.ArrayLike, segment: int,
                       sigma: float = 1.0) -> Array: ...  # (6, nq)
    def equilibrium(self, tau: npt.ArrayLike,
                    q0: Optional[npt.ArrayLike] = None) -> Dict[str, Any]: ...
    def underactuated_reference(self, q_u: npt.ArrayLike,
                                q_a_guess: Optional[npt.ArrayLike] = None) -> Dict[str, Any]: ...

class Controller:
    def __init__(self, robot: Robot, law: str, gains: str,
                 deadband: npt.ArrayLike = ..., reset_integral: bool = False) -> None: ...
    @property
    def law(self) -> str: ...
    @property
    def integral(self) -> Array: ...  # (n_a,)
    def compute(self, q: npt.ArrayLike, qdot: npt.ArrayLike, q_bar_a: npt.ArrayLike,
                dt: float) -> Array: ...  # tau_a (n_a,)
    def reset(self) -> None: ...

def run_experiment(spec: Union[str, Dict[str, Any]], robot: Optional[str] = None,
                   variant: Optional[str] = None, jobs: int = 1,
                   backend: Optional[str] = None,  # 'sim' | 'virtual' | 'devices'
                   rig: Optional[str] = None) -> List[Dict[str, Any]]: ...
def read_log(path: str) -> Tuple[Dict[str, Array], Dict[str, Any]]: ...
def log_array(columns: Dict[str, Array]) -> np.recarray: ...  # one float64 field per column
def log_frame(columns: Dict[str, Array]) -> Any: ...  # pandas.DataFrame
