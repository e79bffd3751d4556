"""fusionpy: the Python side of the fusion-v1 project, importable as a package.

The scripts in tools/ (train.py, export_weights.py, check_weight_file.py, ...) import it as
`from fusionpy import ...`: Python puts a script's own folder on its path, so nothing edits
sys.path. The tests find it through pyproject.toml (`[tool.pytest.ini_options] pythonpath`) or PYTHONPATH=tools.

    errors           fail(): the one way a tool stops on bad input ("TOOL: FILE: FIELD: expected X, found Y")
    ordinal          docs/spec.md §6's ordinal classes, the one formula for the model and the data
    weight_layout    the weight file's byte layout (docs/weight-format.md), for the exporter and the checker
    test_configs     the sizes of the test configurations, shared with the C++ tests (test_configs.json)
    model            fusion-v1 in PyTorch (needs torch)
    training_data    `fusion prep` caches for training (numpy)
    safe_checkpoint  checkpoints loaded without running what a pickle carries (needs torch)
"""
