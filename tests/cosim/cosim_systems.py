"""System descriptions shared by the tests of tests/cosim."""
import json


def oscillator(fmus, stop_time=10.0, macro_step=0.1, k=0.5, **top) -> dict:
    """Mass-spring oscillator split into two toy FMUs (tests/fmi/toy_mass.py, toy_spring.py);
    the soft spring k (N/m, mass 2 kg: omega = 0.5 rad/s) keeps the coupling stable up to
    macro steps of seconds."""
    data = dict(stop_time=stop_time, macro_step=macro_step,
                components={"mass": {"fmu": str(fmus["toy_mass"])},
                            "spring": {"fmu": str(fmus["toy_spring"]), "parameters": {"k": k}}},
                connections=[["mass.v", "spring.v"], ["spring.F", "mass.F"]])
    data.update(top)
    return data


def toml(data: dict) -> str:
    """A system description dict as TOML (components' parameters as inline tables)."""
    def value(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, (list, tuple)):
            return "[" + ", ".join(value(x) for x in v) + "]"
        if isinstance(v, dict):
            return "{ " + ", ".join(f"{json.dumps(k)} = {value(x)}" for k, x in v.items()) + " }"
        return json.dumps(v) if isinstance(v, str) else repr(v)

    lines = [f"{k} = {value(v)}" for k, v in data.items() if k != "components"]
    for name, comp in data["components"].items():
        lines += [f"[components.{name}]"] + [f"{k} = {value(v)}" for k, v in comp.items()]
    return "\n".join(lines) + "\n"

