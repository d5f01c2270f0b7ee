"""The exceptions of ``rclpy.exceptions`` (and a few of rclpy's others) under the same names."""

from __future__ import annotations

from typing import Any


class NotInitializedException(Exception):
    """Raised when a ROS entity is created on a context that was not initialised."""

    def __init__(self, *args: Any) -> None:
        Exception.__init__(self, "rclpy.init() has not been called", *args)


class NameValidationException(Exception):
    """A node name, namespace or topic name is not valid."""


class InvalidNodeNameException(NameValidationException):
    pass


class InvalidNamespaceException(NameValidationException):
    pass


class InvalidTopicNameException(NameValidationException):
    pass


class InvalidQoSProfileException(Exception):
    """A QoS profile is missing settings or uses a policy value that cannot be applied."""


class ParameterException(Exception):
    """Base of the parameter errors; ``parameters`` names the parameters concerned."""

    def __init__(self, error_msg: str, parameters: Any, *args: Any) -> None:
        Exception.__init__(self, f"{error_msg}: {parameters}", *args)
        self.parameters = parameters


class ParameterNotDeclaredException(ParameterException):
    def __init__(self, parameters: Any, *args: Any) -> None:
        ParameterException.__init__(self, "Invalid access to undeclared parameter(s)", parameters, *args)


class ParameterAlreadyDeclaredException(ParameterException):
    def __init__(self, parameters: Any, *args: Any) -> None:
        ParameterException.__init__(self, "Parameter(s) already declared", parameters, *args)


class InvalidParameterException(ParameterException):
    def __init__(self, parameter: Any, *args: Any) -> None:
        ParameterException.__init__(self, "Invalid parameter name", parameter, *args)


class InvalidParameterValueException(ParameterException):
    def __init__(self, parameter: Any, value: Any, reason: str, *args: Any) -> None:
        Exception.__init__(
            self, f"Invalid parameter value ({value}) for parameter. Reason: {reason}", *args)
        self.parameter, self.value, self.reason = parameter, value, reason
        self.parameters = parameter


class InvalidParameterTypeException(ParameterException):
    def __init__(self, desired_parameter: Any, expected_type: Any, *args: Any) -> None:
        name = getattr(desired_parameter, "name", desired_parameter)
        given = getattr(desired_parameter, "type_", None)
        given_name = getattr(given, "name", given)
        Exception.__init__(
            self,
            f"Trying to set parameter '{name}' to a value of type '{given_name}', "
            f"but the parameter's type is '{expected_type}'",
            *args,
        )
        self.parameters = name
        self.desired_parameter, self.expected_type = desired_parameter, expected_type


class ParameterImmutableException(ParameterException):
    def __init__(self, parameters: Any, *args: Any) -> None:
        ParameterException.__init__(self, "Attempt to modify read-only parameter", parameters, *args)


class ParameterUninitializedException(ParameterException):
    def __init__(self, parameters: Any, *args: Any) -> None:
        ParameterException.__init__(self, "The parameter is not initialized", parameters, *args)


class NoParameterOverrideProvidedException(ParameterException):
    def __init__(self, parameters: Any, *args: Any) -> None:
        ParameterException.__init__(
            self, "No parameter override provided for a statically typed parameter "
            "declared without a default value", parameters, *args)


class ROSInterruptException(Exception):
    """Raised when an operation is interrupted by the context shutting down."""

    def __init__(self, *args: Any) -> None:
        Exception.__init__(self, "rclpy.shutdown() has been called", *args)


class ExternalShutdownException(Exception):
    """Raised by an executor when its context is shut down while it waits for work."""

    def __init__(self, *args: Any) -> None:
        Exception.__init__(self, "Context has been shutdown", *args)


class UnknownROSArgsError(ValueError):
    """Command-line ``--ros-args`` contained something ROS does not understand."""
