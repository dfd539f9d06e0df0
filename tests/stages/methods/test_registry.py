import pytest

from artifacts.errors import HtmError
from stages.methods import DEFAULT_METHODS, get_method, method_names, parse_methods

PAPER_METHODS = ("htm", "sptm", "vf-mse", "vf-green", "inverse")
ABLATION = ("cpc-binary", "cpc-energy", "cpc-density", "bce-binary", "bce-energy", "bce-density")


def test_every_method_of_the_comparison_and_the_ablation_is_registered() -> None:
    assert set(PAPER_METHODS + ABLATION) <= set(method_names())
    assert DEFAULT_METHODS == ("htm",)
    for name in method_names():
        method = get_method(name)
        assert method.name == name and method.description
        assert set(method.needs) <= {"classifier", "video", "green_agent"}


def test_methods_name_the_models_they_need_and_the_parameters_that_key_them() -> None:
    assert get_method("sptm").needs == ("classifier",) and get_method("htm").needs == ()
    assert get_method("vf-green").needs == ("video", "green_agent") and get_method("inverse").needs == ()
    assert get_method("sptm").params() == {"scorer": "bce", "weight": "energy"}
    assert (
        get_method("vf-mse").configured("tiny").params() != get_method("vf-mse").configured("quick").params()
    )
    assert get_method("vf-mse").configured("quick").params()["horizon"] == 15


def test_parse_methods_keeps_order_and_drops_repeats() -> None:
    assert parse_methods(" sptm,htm ,sptm") == ("sptm", "htm")


@pytest.mark.parametrize("text", ["", " , ", "htm,nonsense"])
def test_parse_methods_rejects_unknown_or_empty_lists(text: str) -> None:
    with pytest.raises(HtmError, match="choose from"):
        parse_methods(text)


def test_the_methods_option_help_names_every_registered_method() -> None:
    from htmcli.evaluation import MethodsOpt

    help_text = MethodsOpt.__metadata__[0].help
    assert all(name in help_text for name in method_names())


def test_a_method_that_follows_the_green_agent_is_unsupported_where_the_agent_is_another_colour() -> None:
    from stages.methods import unsupported

    assert unsupported(get_method("vf-green"), "wall") is None
    assert unsupported(get_method("vf-mse"), "insertion") is None
    assert "the insertion domain's agent is blue" in str(unsupported(get_method("vf-green"), "insertion"))
