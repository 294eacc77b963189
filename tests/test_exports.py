import procompnav


def test_every_exported_name_resolves():
    for name in procompnav.__all__:
        assert getattr(procompnav, name) is not None, name


def test_unknown_name_raises_attribute_error():
    import pytest

    with pytest.raises(AttributeError):
        procompnav.surely_not_exported  # noqa: B018
