// math.glsl: the guarded versions of two built-ins whose edge cases differ on llvmpipe
// (SPEC.md section 7), with reference.py's names and rules.

// x^e with x^0 = 1 for every x >= 0, including 0: llvmpipe's pow(0, 0) is 0 and pow of a
// negative base is NaN, so clamp the base and test the exponent.
float safe_pow(float base, float exponent) {
    return exponent == 0.0 ? 1.0 : pow(max(base, 0.0), exponent);
}

// v / |v|, or zero for the zero vector (normalize(0) is NaN). When |v|^2 is near the
// denormal range (llvmpipe flushes denormals to zero), dividing by the largest component
// first keeps tiny scenes' vectors unit instead of zero.
vec3 normalize_or_zero(vec3 v) {
    float length_squared = dot(v, v);
    if (length_squared > 1e-30) {
        return v / sqrt(length_squared);  // the common case, far from denormals
    }
    float largest = max(max(abs(v.x), abs(v.y)), abs(v.z));
    if (largest == 0.0) {
        return vec3(0.0);
    }
    vec3 u = v / largest;
    return u / length(u);
}
