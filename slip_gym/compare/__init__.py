"""The agent comparison suite: configs, evaluation jobs, metrics, statistics, reports,
TensorBoard runs and an executor interface (serial, process pool, Ray)."""

from slip_gym.compare.config import AgentSpec, CompareConfig, VariantSpec, load_compare_config
from slip_gym.compare.runner import SUMMARY_COLUMNS, CompareResult, run_compare

__all__ = [
    "SUMMARY_COLUMNS",
    "AgentSpec",
    "CompareConfig",
    "CompareResult",
    "VariantSpec",
    "load_compare_config",
    "run_compare",
]
