"""Test support shared by test/unit and test/integration (importable as ``support``: pytest puts test/ on sys.path
for test/conftest.py)."""
