class Component: pass
class ComponentSet: pass
class VectorResult: pass
class VectorRoom: pass
def detect_regions(*a): pass
def fit_template(*a): pass
def synthesize_vector(*a): pass
