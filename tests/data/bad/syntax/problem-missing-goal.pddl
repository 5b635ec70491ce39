; input: problem
; expect error at "p1": no (:goal ...) section
(define (problem p1)
  (:domain bw)
  (:objects a b c - block)
  (:init (clear a) (clear b) (ontable a) (on b c) (handempty)
         (= (total-cost) 0) (= (weight a) 1) (= (weight b) 2) (= (weight c) 3))
  (:metric minimize (total-cost)))
