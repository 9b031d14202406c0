"""Test-wide settings: every mesh the tests make is checked after every stage.

DELMESH_VALIDATE turns on the pipeline's structural check of the half-edge mesh after
each stage (kernels/integrity.py); a failure raises delmesh.errors.InternalError, so
any test that meshes doubles as a check of the mesh's integrity.
"""
import os

os.environ["DELMESH_VALIDATE"] = "1"
# The suite tests the compiled kernels, which every large input runs on; the
# interpreted engine, which small inputs run on by default, is compared with them
# result by result in test_engine.py.
os.environ.setdefault("DELMESH_ENGINE", "compiled")
