"""The main job: `python -m quadlearn` runs every notebook through papermill (see quadlearn.reporting.notebook_runner)."""

from quadlearn.reporting.notebook_runner import main

if __name__ == "__main__":
    main()
