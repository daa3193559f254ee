// attenuation.glsl: distance attenuation of positional (point and spot) lights.

// The smallest denominator: attenuation stays finite (<= 1e6) at d = 0 with k0 = 0.
// Same constant as reference.ATTENUATION_MIN_DENOMINATOR.
const float ATTENUATION_MIN_DENOMINATOR = 1e-6;

// 1 / (k0 + k1 d + k2 d^2): OpenGL 2.1 spec section 2.14.1, the lecture's attenuation.
float attenuation(float distance, vec3 k) {
    float denominator = k.x + k.y * distance + k.z * distance * distance;
    return 1.0 / max(denominator, ATTENUATION_MIN_DENOMINATOR);
}
