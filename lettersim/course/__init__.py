"""The course: graded exercises in the notebooks, their student versions and their grading.

``python -m lettersim course student --out DIR`` writes the student versions,
``python -m lettersim course grade NOTEBOOK.ipynb --json`` grades one (see ``notebooks/README.md``).
Checks live beside the machinery, one module per notebook, named by it (``nb02_bilateral``: notebook 02).
"""

from lettersim.course.notebooks import (
    STUB,
    course_notebooks,
    exercises,
    grade_notebook,
    score,
    student_version,
    write_student_versions,
)
from lettersim.course.verdict import NOT_DONE, Verdict

__all__ = [
    "NOT_DONE",
    "STUB",
    "Verdict",
    "course_notebooks",
    "exercises",
    "grade_notebook",
    "score",
    "student_version",
    "write_student_versions",
]
