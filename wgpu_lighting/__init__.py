"""wgpu-lighting: the classic OpenGL lighting pipeline on WebGPU, checked against OpenGL and float64."""

__version__ = "0.1.0"
