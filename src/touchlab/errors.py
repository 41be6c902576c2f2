"""One exception type for mistakes a user can fix: the message names the bad value and the fix."""


class TouchlabError(ValueError):
    """A configuration, input or safety error with a message meant for the person running the job."""


class SafetyLimitError(TouchlabError):
    """A motion command would press the sensor deeper than its safety depth, or go where the robot cannot reach."""
