"""Batches of solves into a dataset: specs (`spec`), executors (`executors`), the run (`run`)."""

from zoco.batch.parts import parts_dir
from zoco.batch.run import BatchReport, run_batch, solve_job, split_cores
from zoco.batch.spec import BatchSpec, Job, load_spec, parse_spec

__all__ = ["BatchReport", "BatchSpec", "Job", "load_spec", "parse_spec", "parts_dir", "run_batch", "solve_job",
           "split_cores"]
