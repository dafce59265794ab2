import os
from typing import Any, Iterable, List, Optional, Tuple, Union, overload, Literal

import numpy as np
import numpy.typing as npt

from .errors import CurvbakeError as CurvbakeError
from .errors import InputError as InputError
from .errors import IoError as IoError
from .errors import ResourceError as ResourceError
from .errors import UsageError as UsageError

__version__: str

PathLike = Union[str, os.PathLike[str]]
Vertices = npt.NDArray[Union[np.float32, np.float64]]
Faces = npt.NDArray[Union[np.int32, np.int64, np.uint32]]

@overload
def curvature(
    vertices: Vertices,
    faces: Faces,
    *,
    preset: str = ...,
    scale: Optional[float] = ...,
    method: Optional[str] = ...,
    normalize: Optional[str] = ...,
    principal: Literal[False] = ...,
    threads: Optional[int] = ...,
) -> npt.NDArray[np.float32]: ...
@overload
def curvature(
    vertices: Vertices,
    faces: Faces,
    *,
    preset: str = ...,
    scale: Optional[float] = ...,
    method: Optional[str] = ...,
    normalize: Optional[str] = ...,
    principal: Literal[True],
    threads: Optional[int] = ...,
) -> Tuple[
    npt.NDArray[np.float32],
    npt.NDArray[np.float32],
    npt.NDArray[np.float32],
    npt.NDArray[np.float64],
    npt.NDArray[np.float64],
]: ...
def bake(input: PathLike, output: PathLike, **options: Any) -> dict: ...
def bake_many(inputs: Iterable[PathLike], out_dir: PathLike, **options: Any) -> List[dict]: ...
def inspect(path: PathLike, *, allow_external_uris: bool = ...) -> str: ...
def calibrate(
    input: PathLike,
    output: PathLike,
    *,
    effects: Union[str, Iterable[str]] = ...,
    material: Union[None, str, Iterable[str]] = ...,
    radius: Union[None, float, Iterable[float]] = ...,
    rays: Optional[int] = ...,
    ao_distance: Optional[float] = ...,
    albedo: Optional[float] = ...,
    seed: Optional[int] = ...,
    weld_tolerance: Optional[float] = ...,
    allow_external_uris: bool = ...,
    threads: Optional[int] = ...,
) -> dict: ...
def shader(lang: str, effects: Union[str, Iterable[str]] = ...) -> str: ...
