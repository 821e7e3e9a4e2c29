"""Files: atomic writes of JSON and CSV outputs."""

from pydem_edu.io.files import prepare_output_directory, write_csv, write_json

__all__ = ["prepare_output_directory", "write_csv", "write_json"]
