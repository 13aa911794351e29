# Conda environment for every rule (snakemake --sdm conda). The package itself is installed
# from this repository with pip, as in the README. Snakemake copies this file to
# <workdir>/.snakemake/conda/<hash>.yaml and conda resolves the pip path from there, so `../..`
# is the working directory: run from the repository root with the default --conda-prefix.
# python=3.11 matches the venv (Snakemake's script preamble imports its own package).
channels:
  - conda-forge
  - nodefaults
dependencies:
  - python=3.11
  - numpy>=1.26
  - scipy>=1.13
  - pandas>=2.2
  - h5py>=3.10
  - matplotlib>=3.8
  - numba>=0.60
  - pyyaml>=6
  - jsonschema>=4.18
  - pip
  - pip:
      - -e ../..
